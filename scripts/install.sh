#!/usr/bin/env bash
# One install script for `make setup` and the Dockerfile.
#   scripts/install.sh system   apt packages for headless rendering (root only; skipped otherwise)
#   scripts/install.sh python   the project into $VENV from the lock file (default .venv)
#   scripts/install.sh orchestrator
#                               Snakemake + its SLURM plugin into $ORCHESTRATOR_VENV (default
#                               .venv-orchestrator), rebuilt only when its requirements change
#   scripts/install.sh          all three
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
VENV=${VENV:-$root/.venv}
ORCHESTRATOR_VENV=${ORCHESTRATOR_VENV:-$root/.venv-orchestrator}
PYTHON=${PYTHON:-python3.11}
command -v "$PYTHON" >/dev/null || PYTHON=python3  # the venvs' interpreter
LOCK=$root/requirements/lock.txt
CUDA_LOCK=$root/requirements/lock-cuda.txt
EXTRAS=${EXTRAS:-dev,sam2}

# EGL/OSMesa for MuJoCo, Vulkan (lavapipe on CPU) for SAPIEN, and what OpenCV's wheel
# (opencv-python, which robosuite imports) links beyond the libraries it bundles.
SYSTEM_PACKAGES=(libegl1 libegl-mesa0 libgl1-mesa-dri libosmesa6 libgles2 libglfw3
  mesa-vulkan-drivers libvulkan1 vulkan-tools libglib2.0-0 libsm6 libice6)
# SAPIEN 3 needs descriptorBindingPartiallyBound, which lavapipe has from Mesa 23 on.
MIN_MESA_MAJOR=23

log() { echo "[install] $*"; }
# shellcheck source=scripts/lib/apt_archive.sh
. "$root/scripts/lib/apt_archive.sh"

missing_packages() {
  local p
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}

mesa_major() {
  dpkg-query -W -f='${Version}' mesa-vulkan-drivers 2>/dev/null | sed -E 's/^([0-9]+:)?([0-9]+).*/\2/'
}

add_backports() {
  local codename uri file
  codename=$(. /etc/os-release && echo "${VERSION_CODENAME:-}")
  file=/etc/apt/sources.list.d/focus-backports.sources
  [ -n "$codename" ] || { log "unknown Debian release: cannot add backports"; return 1; }
  uri=$(debian_archive_uri "$codename")
  [ -n "$uri" ] || { log "no Debian archive found in the apt sources: cannot add backports"; return 1; }
  log "adding ${codename}-backports from $uri"
  cat > "$file" <<SRC
Types: deb
URIs: $uri
Suites: ${codename}-backports
Components: main
Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg
SRC
  apt-get update -q
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q -t "${codename}-backports" mesa-vulkan-drivers
}

install_system() {
  if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    log "not root or no apt-get: skipping system packages (${SYSTEM_PACKAGES[*]})"
    return 0
  fi
  local missing
  missing=$(missing_packages "${SYSTEM_PACKAGES[@]}")
  if [ -n "$missing" ]; then
    log "installing: $missing"
    apt-get update -q
    # shellcheck disable=SC2086
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $missing
  fi
  local major
  major=$(mesa_major)
  if [ -n "$major" ] && [ "$major" -lt "$MIN_MESA_MAJOR" ]; then
    log "Mesa $major < $MIN_MESA_MAJOR: SAPIEN cannot render on the CPU with it"
    add_backports || log "WARNING: ManiSkill rendering on the CPU will fail without Mesa >= $MIN_MESA_MAJOR"
  fi
  log "system packages ok (Mesa $(mesa_major))"
}

# SAM 2 (the `sam2` mask source, extra `sam2`). Its video predictor needs the extra's hydra-core
# and iopath, not torchvision, which the sdist requires and which does not import beside the
# pinned CPU torch: so the package goes in without its dependencies, built against the
# installed torch (build isolation would fetch another torch for the build) and without its
# CUDA extension (an optional hole filling that SAM 2 skips with a warning).
install_sam2() {
  SAM2_BUILD_CUDA=0 "$VENV/bin/python" -m pip install -q --no-deps --no-build-isolation \
    -c "$LOCK" sam2
}

install_python() {
  if [ ! -x "$VENV/bin/python" ]; then
    log "creating $VENV with $PYTHON"
    "$PYTHON" -m venv "$VENV"
  fi
  "$VENV/bin/python" -m pip install -q --upgrade "pip==$(grep -E '^pip==' "$LOCK" | cut -d= -f3)"
  # torch first, alone: its pinned CPU wheel must never be replaced by a resolver's pick.
  # The CUDA pins matter only where torch resolves to the CUDA build (the GPU image).
  "$VENV/bin/python" -m pip install -q -c "$LOCK" -c "$CUDA_LOCK" torch
  "$VENV/bin/python" -m pip install -q -c "$LOCK" -c "$CUDA_LOCK" -e "$root[$EXTRAS]"
  if [[ ",$EXTRAS," == *,sam2,* ]]; then install_sam2; fi
  log "python environment ok: $VENV"
}

# The orchestrator's environment (docs/cluster.md; the SLURM tests use it), apart from the
# project's: the SLURM plugin needs numpy >= 2, robosuite numpy < 2. A stamp holds the digest of
# requirements/orchestrator.txt; another digest means a fresh environment, so that no package
# a changed file dropped stays behind.
install_orchestrator() {
  local requirements=$root/requirements/orchestrator.txt stamp=$ORCHESTRATOR_VENV/requirements.sha256
  local digest
  digest=$(sha256sum "$requirements" | cut -d' ' -f1)
  if [ "$(cat "$stamp" 2>/dev/null)" = "$digest" ]; then
    log "orchestrator environment ok: $ORCHESTRATOR_VENV (up to date)"
    return 0
  fi
  log "creating $ORCHESTRATOR_VENV with $PYTHON"
  rm -rf "$ORCHESTRATOR_VENV"
  "$PYTHON" -m venv "$ORCHESTRATOR_VENV"
  "$ORCHESTRATOR_VENV/bin/python" -m pip install -q -r "$requirements"
  echo "$digest" > "$stamp"
  log "orchestrator environment ok: $ORCHESTRATOR_VENV"
}

case "${1:-all}" in
  system) install_system ;;
  python) install_python ;;
  orchestrator) install_orchestrator ;;
  all) install_system; install_python; install_orchestrator ;;
  *) echo "usage: $0 [system|python|orchestrator|all]" >&2; exit 2 ;;
esac
