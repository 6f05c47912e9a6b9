# Sourced by the container scripts (scripts/image.sh, scripts/debian_base.sh, scripts/image_pipeline.sh).
# Sets ENGINE (docker where its daemon answers, else podman) and, for podman on hosts that need
# them, ENGINE_FLAGS (global options) and LIMIT_FLAGS (for build and run):
# - crun, podman's default runtime, refuses cgroups v1 or hybrid ("cgroups in hybrid mode not
#   supported"); runc with the cgroupfs manager runs there;
# - podman's default ulimits (nofile 1048576) are refused where the hard limit is lower, and
#   here runc is refused an nproc limit above the kernel's pid_max (32768) as well.
# Where neither engine runs, podman is installed (as root with apt-get, as scripts/local_slurm.sh
# installs its packages), runc beside it where crun cannot run.

# require COMMAND...: the Debian packages of those names (each ships its command) where the
# command is missing, installed as root with apt-get; elsewhere one line says what to install.
require() {
  local missing=() c
  for c in "$@"; do command -v "$c" >/dev/null || missing+=("$c"); done
  [ ${#missing[@]} = 0 ] && return 0
  if [ "$(id -u)" != 0 ] || ! command -v apt-get >/dev/null; then
    echo "not installed: ${missing[*]} (Debian, as root: apt-get install ${missing[*]})" >&2
    exit 2
  fi
  echo "[engine] installing ${missing[*]}"
  apt-get update -q >/dev/null
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends "${missing[@]}" >/dev/null
}

ENGINE_FLAGS=()
LIMIT_FLAGS=()
if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
  ENGINE=docker
else
  ENGINE=podman
  if [ "$(stat -fc %T /sys/fs/cgroup)" != cgroup2fs ]; then
    require podman runc
    ENGINE_FLAGS=(--runtime runc --cgroup-manager cgroupfs)
  else
    require podman
  fi
  nofile=$(ulimit -Hn)
  nproc=$(ulimit -Hu)
  pid_max=$(cat /proc/sys/kernel/pid_max)
  if [ "$nproc" = unlimited ] || [ "$nproc" -gt "$pid_max" ]; then nproc=$pid_max; fi
  [ "$nofile" = unlimited ] || LIMIT_FLAGS+=(--ulimit "nofile=$nofile:$nofile")
  LIMIT_FLAGS+=(--ulimit "nproc=$nproc:$nproc")
fi
# The image `make image` tags: focus-repro:<the project's version>.
DEFAULT_TAG=focus-repro:$(sed -nE 's/^version = "(.*)"/\1/p' pyproject.toml | head -n 1)
engine() { "$ENGINE" "${ENGINE_FLAGS[@]}" "$@"; }
