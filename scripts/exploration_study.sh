#!/usr/bin/env bash
# Runs (or resumes) the exploration study of config/study.yaml: rs_lift, 30k frames, the four
# agents and the random control, two seeds, both protocols; about three hours per protocol on
# 2 cores (measured: docs/evidence/README.md). Every run checkpoints every 2,000 frames:
# stopped or killed, the same command goes on from there. Results in results/study/, the
# report with its tables, figures and data in reports/study/, then copied to
# docs/evidence/study/.
# Arguments go to snakemake (e.g. --config 'protocols=[text]' for one protocol's report).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
snakemake --cores "${CORES:-all}" --configfile config/study.yaml --rerun-incomplete "$@"
rm -rf docs/evidence/study
cp -r reports/study docs/evidence/study
