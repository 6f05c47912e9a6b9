#!/usr/bin/env bash
# Regenerates docs/evidence/spread/: how far the probe's numbers move when only the machine's
# arithmetic changes (issue 24 item 5). First, this machine's docs/evidence (the text run of
# scripts/probe_evidence.sh, run that first) beside the one shipped at 803221c, made on another
# machine (spread/machines/). Then rs_lift under `text`, the evidence recipe, 1000 updates,
# against that text run (one thread, this CPU's own kernels):
#   blas_data     the probe data recorded with OpenBLAS's Prescott (SSE3) kernels, not the
#                 CPU's own: numpy's inv/pinv/dot in robosuite's OSC controller round otherwise
#   threads2      the models trained with 2 threads instead of 1
#   aten_default  the models trained with PyTorch's unvectorised CPU kernels
# A run with a probe.json (a dataset with a dataset.json) is kept: rerunning goes on.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/probe_recipe.sh
export PATH="$PWD/.venv/bin:$PATH"
RESULTS=${RESULTS:-results/evidence/spread}
TEXT=${TEXT:-results/evidence/text/probe/rs_lift}
if [ ! -f "$TEXT/probe.json" ]; then
    echo "no $TEXT/probe.json: run scripts/probe_evidence.sh first" >&2
    exit 1
fi
mkdir -p "$RESULTS/803221c"
git show 803221c:docs/evidence/metrics.csv > "$RESULTS/803221c/metrics.csv"
focus probe-compare --updates 5000 --window 1000 --out docs/evidence/spread/machines \
    --run here=docs/evidence --run 803221c="$RESULTS/803221c"
SEARCH=(--env rs_lift --budget quick --protocol text --set probe.train_episodes=42
    "${EVIDENCE_PINS[@]}"
    --set probe.updates=1000 --set probe.eval_every=500)

record() {  # NAME VAR=VALUE...: the probe data under those environment variables
    local name=$1
    shift
    [ -f "$RESULTS/$name/data/dataset.json" ] && return 0
    env OMP_NUM_THREADS=1 "$@" focus probe-data "${SEARCH[@]}" --out "$RESULTS/$name/data" \
        > "$RESULTS/$name.data.log" 2>&1
}

train() {  # NAME DATA VAR=VALUE...: both models trained under those environment variables
    local name=$1 data=$2
    shift 2
    [ -f "$RESULTS/$name/probe.json" ] && return 0
    env "$@" focus probe "${SEARCH[@]}" --data "$data" --out "$RESULTS/$name" \
        > "$RESULTS/$name.log" 2>&1
}

(
    record blas_data OPENBLAS_CORETYPE=Prescott
    train blas_data "$RESULTS/blas_data/data" OMP_NUM_THREADS=1
) &
first=$!
(
    train threads2 "$TEXT/data" OMP_NUM_THREADS=2
    train aten_default "$TEXT/data" OMP_NUM_THREADS=1 ATEN_CPU_CAPABILITY=default
) &
wait "$first"
wait $!
focus probe-compare --updates 1000 --window 500 --out docs/evidence/spread --run text="$TEXT" \
    --run blas_data="$RESULTS/blas_data" --run threads2="$RESULTS/threads2" \
    --run aten_default="$RESULTS/aten_default"
