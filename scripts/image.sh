#!/usr/bin/env bash
# `make image`: the Dockerfile built with docker or podman (whichever runs here) as
# focus-repro:<version>.
#   BASE_IMAGE=<image>  the base (default: the Dockerfile's CUDA runtime; scripts/debian_base.sh
#                       makes a Debian 12 one where no registry can be reached)
#   ASSETS=skip         no ManiSkill asset download (its host unreachable); the image says so
#   TORCH=cuda          torch's CUDA build and the nvidia wheels of lock-cuda.txt from the
#                       indexes, even where the host's find-links hold a CPU torch (they are
#                       left out); the build fails unless torch reports a CUDA version
# With podman, the build installs from the host's pip configuration (scripts/host_pip.py).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=scripts/lib/engine.sh
. scripts/lib/engine.sh
TAG=${TAG:-$DEFAULT_TAG}
args=(--tag "$TAG" --network host "${LIMIT_FLAGS[@]}")
[ -z "${BASE_IMAGE:-}" ] || args+=(--build-arg "BASE_IMAGE=$BASE_IMAGE")
case "${ASSETS:-download}" in
  download) ;;
  skip) args+=(--build-arg MANISKILL_ASSETS=skip) ;;
  *) echo "ASSETS must be download or skip, not '$ASSETS'" >&2; exit 2 ;;
esac
pip_flags=()
case "${TORCH:-any}" in
  any) ;;
  cuda) args+=(--build-arg TORCH=cuda); pip_flags+=(--no-find-links) ;;
  *) echo "TORCH must be any or cuda, not '$TORCH'" >&2; exit 2 ;;
esac
staging=$(mktemp -d)
trap 'rm -rf "$staging"' EXIT
if [ "$ENGINE" = podman ]; then
  python=python3
  [ ! -x .venv/bin/python ] || python=.venv/bin/python
  while read -r volume; do args+=(--volume "$volume"); done < <("$python" scripts/host_pip.py "${pip_flags[@]}" "$staging")
else
  echo "[image] docker build mounts no host folders: the host's pip configuration is not used"
fi
echo "[image] $ENGINE build $TAG"
start=$(date +%s)
engine build "${args[@]}" .
echo "[image] $TAG built in $(($(date +%s) - start)) s, $(engine image inspect --format '{{.Size}}' "$TAG" |
  awk '{printf "%.2f GB", $1/1e9}')"
