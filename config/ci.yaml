# The pipeline test: the same DAG shape as `quick`, a few hundred frames per run.
profile: ci                    # run settings: config/runs/ci.yaml
scale: >-
  CI SCALE: a few hundred frames per run; a test of the pipeline, not a result.
envs: [rs_lift]
agents: [focus, dreamer, p2e, apt]
controls: [random]            # explore only: uniform random actions (focus/agents/control.py)
seeds: [0]
dense:
  envs: [rs_lift]
  agents: [focus, dreamer]
probe:
  envs: [rs_lift]
  # its budget: `probe` in config/runs/<profile>.yaml
recon:
  envs: [rs_lift]
env_notes:
  ms_faucet: "ManiSkill env, needs its downloaded assets (focus assets download); not in this profile"
  ms_banana: "ManiSkill env, needs its downloaded assets (focus assets download); not in this profile"
  ms_can: "ManiSkill env, needs its downloaded assets (focus assets download); not in this profile"
results: results
container: docker://ghcr.io/focus-repro/focus:0.1.0  # built from Dockerfile
reports: reports
resources:
  train: {gpus: 0, mem_mb: 4000, runtime: 30, threads: 1}
  light: {gpus: 0, mem_mb: 2000, runtime: 10, threads: 1}
