#!/usr/bin/env bash
# The GPU check (about 8 minutes on one GPU and a 16-core node), printing everything it
# measures:
#   1. the GPU, driver and torch build;
#   2. bench_update.py at paper size: ms per update of the four agents, FOCUS / Dreamer ratio
#      (target <= 1.6);
#   3. compile: true against eager at paper size (FOCUS and Dreamer);
#   4. bench_loop.py at paper size for a few thousand frames, MuJoCo on EGL: the serial loop
#      against the pool of the paper budget's E with overlap, and the projection of one
#      paper exploration run with FOCUS's measured t_update;
#   5. the env check of rs_lift with the GPU renderer, and the GL renderer EGL gave MuJoCo.
# Each part has its own time limit, so one slow part cannot take the others' time.
#
#     benchmarks/gpu_check.sh                      # on the GPU machine, from the checkout
#     PRESET=small BUDGET=quick FRAMES=1000 ENVS=2 benchmarks/gpu_check.sh    # CPU smoke run
set -uo pipefail
cd "$(dirname "$0")/.."
PY=${PY:-.venv/bin/python}
PRESET=${PRESET:-paper}
BUDGET=${BUDGET:-paper}
FRAMES=${FRAMES:-5000}
ENVS=${ENVS:-10}
OUT=${OUT:-$(mktemp -d)}
CORES=$(getconf _NPROCESSORS_ONLN)  # not nproc, which follows OMP_NUM_THREADS
mkdir -p "$OUT"
export MUJOCO_GL=egl PYOPENGL_PLATFORM=egl PYTHONPATH=$PWD${PYTHONPATH:+:$PYTHONPATH}

part() { echo; echo "=== $1 ($(date +%T), load $(cut -d' ' -f1-3 /proc/loadavg))"; }

part "1. device"
nvidia-smi --query-gpu=name,memory.total,driver_version --format=csv || echo "no nvidia-smi"
echo "cores: $CORES"
$PY -c "import torch; print('torch', torch.__version__, 'cuda', torch.version.cuda,
    torch.cuda.get_device_name(0) if torch.cuda.is_available() else 'no CUDA device')"

part "2. update cost, $PRESET preset"
timeout 150 $PY benchmarks/bench_update.py --presets "$PRESET" --repeats 5 | tee "$OUT/update.txt"

part "3. compile: true against eager, $PRESET preset"
timeout 200 $PY benchmarks/bench_update.py --presets "$PRESET" --agents focus dreamer \
    --repeats 5 --compile

part "4. loop, $PRESET preset, $BUDGET schedule, $FRAMES frames per run"
T_UPDATE=$(awk -v p="$PRESET" '$1 == "focus" && $2 == p {print $3 / 1000}' "$OUT/update.txt")
timeout 270 $PY benchmarks/bench_loop.py --preset "$PRESET" --budget "$BUDGET" \
    --frames "$FRAMES" --envs "$ENVS" --ms-env "" --pool-steps 125 --cores "$CORES" \
    --t-update "${T_UPDATE:-0.1}"

part "5. env check of rs_lift, MuJoCo on EGL"
$PY -c "
from mujoco.egl import GLContext
from OpenGL import GL
context = GLContext(64, 64)
context.make_current()
print('GL renderer:', GL.glGetString(GL.GL_RENDERER).decode(), '|', GL.glGetString(GL.GL_VENDOR).decode())
context.free()"
timeout 60 $PY -m focus.cli check-env rs_lift --out "$OUT/card"
echo; echo "outputs in $OUT"
