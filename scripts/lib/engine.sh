# Sourced by the container scripts (scripts/image.sh, scripts/debian_base.sh, scripts/image_pipeline.sh).
# Sets ENGINE (docker where its daemon answers, else podman) and, for podman on hosts that need
# them, ENGINE_FLAGS (global options) and LIMIT_FLAGS (for build and run):
# - crun, podman's default runtime, refuses cgroups v1 or hybrid ("cgroups in hybrid mode not
#   supported"); runc with the cgroupfs manager runs there;
# - podman's default ulimits (nofile 1048576) are refused where the hard limit is lower, and
#   here runc is refused an nproc limit above the kernel's pid_max (32768) as well.
ENGINE_FLAGS=()
LIMIT_FLAGS=()
if command -v docker >/dev/null && docker info >/dev/null 2>&1; then
  ENGINE=docker
elif command -v podman >/dev/null; then
  ENGINE=podman
  if [ "$(stat -fc %T /sys/fs/cgroup)" != cgroup2fs ]; then
    ENGINE_FLAGS=(--runtime runc --cgroup-manager cgroupfs)
  fi
  nofile=$(ulimit -Hn)
  nproc=$(ulimit -Hu)
  pid_max=$(cat /proc/sys/kernel/pid_max)
  if [ "$nproc" = unlimited ] || [ "$nproc" -gt "$pid_max" ]; then nproc=$pid_max; fi
  [ "$nofile" = unlimited ] || LIMIT_FLAGS+=(--ulimit "nofile=$nofile:$nofile")
  LIMIT_FLAGS+=(--ulimit "nproc=$nproc:$nproc")
else
  echo "neither docker (with a running daemon) nor podman is installed" >&2
  exit 2
fi
# The image `make image` tags: focus-repro:<the project's version>.
DEFAULT_TAG=focus-repro:$(sed -nE 's/^version = "(.*)"/\1/p' pyproject.toml | head -n 1)
engine() { "$ENGINE" "${ENGINE_FLAGS[@]}" "$@"; }
