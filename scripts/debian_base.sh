#!/usr/bin/env bash
# A Debian 12 base image for the Dockerfile where no image registry can be reached:
# debootstrap from the Debian archive this machine's apt already uses, then imported.
#   scripts/debian_base.sh [TAG]         (default focus-repro-base:bookworm; root)
#   make image BASE_IMAGE=<TAG> ASSETS=skip
set -euo pipefail
cd "$(dirname "$0")/.."
TAG=${1:-focus-repro-base:bookworm}
SUITE=bookworm
# shellcheck source=scripts/lib/engine.sh
. scripts/lib/engine.sh
# shellcheck source=scripts/lib/apt_archive.sh
. scripts/lib/apt_archive.sh
require debootstrap
mirror=$(debian_archive_uri "$SUITE")
[ -n "$mirror" ] || { echo "no Debian $SUITE archive in this machine's apt sources" >&2; exit 2; }
root=$(mktemp -d)
trap 'rm -rf "$root"' EXIT
echo "[base] debootstrap $SUITE from $mirror"
debootstrap --variant=minbase --include=ca-certificates "$SUITE" "$root" "$mirror" >"$root.log" 2>&1 ||
  { tail -n 20 "$root.log" >&2; exit 1; }
rm -f "$root.log"
cat >"$root/etc/apt/sources.list" <<SRC
deb $mirror $SUITE main
deb $mirror $SUITE-updates main
SRC
rm -rf "$root"/var/lib/apt/lists/* "$root"/var/cache/apt/archives/*.deb
tar -C "$root" -c . | engine import --change 'CMD ["/bin/bash"]' - "$TAG" >/dev/null
echo "[base] $TAG: $(engine image inspect --format '{{.Size}}' "$TAG" | awk '{printf "%.0f MB", $1/1e6}')"
