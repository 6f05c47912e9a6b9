#!/usr/bin/env bash
# Regenerates docs/evidence/: the world-model probe of rs_lift and rs_stack at the scale of
# issue 10's search (the `quick` budget's data and `small` models, 42 training episodes, 5000
# updates), both envs side by side, one thread each. About 1 h 10 min on 2 CPU cores.
# PROTOCOL=code (config/protocols/) writes docs/evidence/code/ from results/evidence/code.
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
PROTOCOL=${PROTOCOL:-text}
if [ "$PROTOCOL" = text ]; then OUT=docs/evidence; else OUT=docs/evidence/$PROTOCOL; fi
RESULTS=${RESULTS:-results/evidence/$PROTOCOL}
mkdir -p "$RESULTS"
SEARCH=(--protocol "$PROTOCOL" --set probe.train_episodes=42 --set probe.updates=5000
    --set probe.eval_every=500)
pids=()
for env in rs_lift rs_stack; do
    (
        export OMP_NUM_THREADS=1
        focus probe-data --env "$env" --budget quick "${SEARCH[@]}" --out "$RESULTS/probe/$env/data"
        focus probe --env "$env" --budget quick "${SEARCH[@]}" \
            --data "$RESULTS/probe/$env/data" --out "$RESULTS/probe/$env"
    ) > "$RESULTS.$env.log" 2>&1 &
    pids+=($!)
done
for pid in "${pids[@]}"; do  # a failed env stops the script (its log says why)
    wait "$pid"
done
focus probe-summary --results "$RESULTS" --out "$OUT"
