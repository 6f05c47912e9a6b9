#!/usr/bin/env bash
# Regenerates docs/evidence/ablations/: the world-model probe of rs_stack with one of the
# authors' code's differences (config/protocols/code.yaml) switched on over the paper's text,
# on the text probe's own data and seed (the same batches), beside the text and code runs of
# scripts/probe_evidence.sh (run that first, for PROTOCOL=text and PROTOCOL=code):
#   positions     every model sees the objects' positions (A1); Dreamer predicts them from its
#                 proprio head (B1), FOCUS from each object latent (B2)
#   object_heads  FOCUS's position heads alone (B2); Dreamer as in the text run
#   camera        the code protocol's robosuite camera (J1) in the recorded data
#   rgb_only      RGB only in and out, no depth (A4)
# Two runs side by side, one thread each; about 40 min per run of 4000 updates on 2 cores.
# A run with a probe.json is kept: rerunning goes on with the ones not done.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/probe_recipe.sh
export PATH="$PWD/.venv/bin:$PATH"
RESULTS=${RESULTS:-results/evidence/ablations}
TEXT=${TEXT:-results/evidence/text/probe/rs_stack}
CODE=${CODE:-results/evidence/code/probe/rs_stack}
UPDATES=${UPDATES:-4000}
finished() {  # RUN...: each a finished probe of scripts/probe_evidence.sh, or an error
    for run in "$@"; do
        if [ ! -f "$run" ]; then
            echo "no $run: run scripts/probe_evidence.sh first (PROTOCOL=text and code)" >&2
            exit 1
        fi
    done
}
finished "$TEXT/data/dataset.json"
mkdir -p "$RESULTS"
SEARCH=(--env rs_stack --budget quick --protocol text --set probe.train_episodes=42
    "${EVIDENCE_PINS[@]}"
    --set probe.updates="$UPDATES" --set probe.eval_every=500)
CAMERA=$(python -c 'from focus.protocols import load_protocol
import json
print(json.dumps(load_protocol("code").envs["robosuite"]["camera"]))')

ablate() {  # NAME DATA [--agent-set ...]: one probe run, unless it finished before
    local name=$1 data=$2
    shift 2
    [ -f "$RESULTS/$name/probe.json" ] && return 0
    OMP_NUM_THREADS=1 focus probe "${SEARCH[@]}" --data "$data" --out "$RESULTS/$name" "$@" \
        > "$RESULTS/$name.log" 2>&1
}

(
    ablate positions "$TEXT/data" --agent-set object_pos.encoder=true \
        --agent-set dreamer:object_pos.decoder=true --agent-set focus:object_pos.object_heads=true
    ablate object_heads "$TEXT/data" --agent-set focus:object_pos.object_heads=true
) &
first=$!
(
    if [ ! -f "$RESULTS/camera/data/dataset.json" ]; then
        OMP_NUM_THREADS=1 focus probe-data "${SEARCH[@]}" --set "env_overrides={camera: $CAMERA}" \
            --out "$RESULTS/camera/data" > "$RESULTS/camera.data.log" 2>&1
    fi
    ablate camera "$RESULTS/camera/data"
    ablate rgb_only "$TEXT/data" --agent-set depth=false
) &
wait "$first"
wait $!
finished "$TEXT/probe.json" "$CODE/probe.json"
focus probe-compare --updates "$UPDATES" --out docs/evidence/ablations --run text="$TEXT" \
    --run positions="$RESULTS/positions" --run object_heads="$RESULTS/object_heads" \
    --run camera="$RESULTS/camera" --run rgb_only="$RESULTS/rgb_only" --run code="$CODE"
