adapt:
  envs: []
agents:
- focus
- dreamer
- p2e
budget: study
container: docker://ghcr.io/focus-repro/focus:0.1.0
controls:
- random
dense:
  agents:
  - focus
  - dreamer
  envs: []
env_notes:
  ms_banana: 'a ManiSkill env, which needs downloaded assets: run `focus assets download`,
    then add it to `envs:` in the pipeline config (config/paper.yaml runs all five
    envs).'
  ms_can: 'a ManiSkill env, which needs downloaded assets: run `focus assets download`,
    then add it to `envs:` in the pipeline config (config/paper.yaml runs all five
    envs).'
  ms_faucet: 'a ManiSkill env, which needs downloaded assets: run `focus assets download`,
    then add it to `envs:` in the pipeline config (config/paper.yaml runs all five
    envs).'
envs:
- rs_lift
offline: null
probe:
  envs: []
protocols:
- code
recon:
  envs: []
reports: reports/study
resources:
  light:
    gpus: 0
    mem_mb: 2000
    runtime: 15
    threads: 1
  train:
    gpus: 0
    mem_mb: 4000
    runtime: 60
results: results/study
scale: 'STUDY SCALE: 30k exploration frames on rs_lift, two seeds, small agents, both
  protocols; Table 2''s metrics and curves only (no adaptation, dense tasks, probe
  or offline runs).'
seeds:
- 0
- 1
