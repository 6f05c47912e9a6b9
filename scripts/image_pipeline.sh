#!/usr/bin/env bash
# The image checked as a cluster job would use it: its torch (version, CUDA version or None),
# `focus check-env rs_lift`, then the ci pipeline to REPORT.md, as the image's own non-root
# user, with everything written to OUT on this machine (mounted at /out).
#   scripts/image_pipeline.sh OUT [IMAGE]     (IMAGE: focus-repro:<version>, as `make image`)
set -euo pipefail
cd "$(dirname "$0")/.."
[ $# -ge 1 ] || { echo "usage: $0 OUT [IMAGE]" >&2; exit 2; }
# shellcheck source=scripts/lib/engine.sh
. scripts/lib/engine.sh
OUT=$(mkdir -p "$1" && cd "$1" && pwd)
IMAGE=${2:-$DEFAULT_TAG}
# OUT is written by the image's user: its uid owns the folder.
uid=$(engine run --rm "${LIMIT_FLAGS[@]}" "$IMAGE" id -u)
[ "$uid" != 0 ] || { echo "$IMAGE runs as root: expected its non-root user" >&2; exit 1; }
chown "$uid" "$OUT"
start=$(date +%s)
engine run --rm --network host "${LIMIT_FLAGS[@]}" --volume "$OUT:/out" "$IMAGE" bash -c '
  set -euo pipefail
  echo "[image] $(id -un) (uid $(id -u)) in $(pwd), $(python --version)," \
    "torch $(python -c "import torch; print(torch.__version__, \"CUDA\", torch.version.cuda)")"
  focus check-env rs_lift --out /out/envcheck/rs_lift
  snakemake --cores 2 --configfile config/ci.yaml --config results=/out/results reports=/out/reports
'
echo "[image] ci pipeline in $IMAGE: $(($(date +%s) - start)) s; $OUT/reports/REPORT.md"
