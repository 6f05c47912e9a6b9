# The pipeline test: the same DAG shape as `quick`, a few hundred frames per run, one env.
# An overlay of config/config.yaml: Snakemake merges it over that file key by key (a mapping
# here changes only the keys it names, a list replaces the whole list), so it holds only what
# differs.
budget: ci                     # run settings: config/budgets/ci.yaml
protocols: [text]              # the pipeline test adds FOCUS's `code` runs and probe data
scale: >-
  CI SCALE: a few hundred frames per run; a test of the pipeline, not a result.
envs: [rs_lift]
# FOCUS and Dreamer (with the control) under `text` keep the suite within its time; P2E and
# APT run end to end in tests/test_runtime.py, every agent's exploration under `code` in
# tests/test_protocols.py.
agents: [focus, dreamer]
adapt: {envs: [rs_lift]}
dense: {envs: [rs_lift]}
probe: {envs: [rs_lift]}
recon: {envs: [rs_lift]}
offline: null                  # no recorded dataset to train on offline
resources:
  train: {runtime: 30}
  light: {runtime: 10}
