#!/usr/bin/env bash
# Regenerates docs/evidence/: the world-model probe of rs_lift and rs_stack at the scale of
# issue 10's search (the `quick` budget's probe settings and `small` models, 42 training and 14
# held-out episodes, 5000 updates), both envs side by side, one thread each. About 1 h 10 min on 2 CPU cores.
# PROTOCOL=code (config/protocols/) writes docs/evidence/code/ from results/evidence/code.
# SEED=k (data and models; default 0) writes docs/evidence/seeds/<protocol>_seed<k>/ and
# compares it with seed 0 at UPDATES (default 5000; a multiple of 500, the evaluations' step,
# up to seed 0's 5000) in docs/evidence/seeds/<protocol>_seed<k>_vs_seed0/<env>/ (seed 0's
# results/evidence/<protocol>/ must be there).
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/lib/probe_recipe.sh
export PATH="$PWD/.venv/bin:$PATH"
PROTOCOL=${PROTOCOL:-text}
SEED=${SEED:-0}
UPDATES=${UPDATES:-5000}
if [ "$PROTOCOL" = text ]; then FIRST=docs/evidence; else FIRST=docs/evidence/$PROTOCOL; fi
if [ "$SEED" -eq 0 ] && [ "$UPDATES" -ne 5000 ]; then
    echo "seed 0 is the evidence at 5000 updates; UPDATES=$UPDATES is for another SEED" >&2
    exit 1
fi
if [ $((UPDATES % 500)) -ne 0 ] || [ "$UPDATES" -gt 5000 ]; then
    echo "UPDATES=$UPDATES: a multiple of 500 up to 5000 (seed 0's evaluations)" >&2
    exit 1
fi
if [ "$SEED" -eq 0 ]; then
    OUT=$FIRST
    RESULTS=${RESULTS:-results/evidence/$PROTOCOL}
else
    OUT=docs/evidence/seeds/${PROTOCOL}_seed$SEED
    RESULTS=${RESULTS:-results/evidence/${PROTOCOL}_seed$SEED}
fi
if [ "$SEED" -ne 0 ] && [ ! -f "results/evidence/$PROTOCOL/probe/rs_stack/probe.json" ]; then
    echo "no results/evidence/$PROTOCOL/probe/*/probe.json: run seed 0 first" >&2
    exit 1
fi
mkdir -p "$RESULTS"
SEARCH=(--protocol "$PROTOCOL" --seed "$SEED" --set probe.train_episodes=42
    "${EVIDENCE_PINS[@]}"
    --set probe.updates="$UPDATES" --set probe.eval_every=500)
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
if [ "$SEED" -ne 0 ]; then  # each env against seed 0's run (scripts/probe_evidence.sh)
    for env in rs_lift rs_stack; do
        focus probe-compare --updates "$UPDATES" --window 1000 \
            --out "docs/evidence/seeds/${PROTOCOL}_seed${SEED}_vs_seed0/$env" \
            --run "seed0=results/evidence/$PROTOCOL/probe/$env" --run "seed$SEED=$RESULTS/probe/$env"
    done
fi
