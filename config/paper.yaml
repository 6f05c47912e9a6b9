# The paper's protocol (SPEC section 1): every env, agent and seed, paper-size agents, CUDA.
profile: paper                 # run settings: config/runs/paper.yaml
scale: >-
  PAPER SCALE: 2M exploration frames, 100k adaptation frames, 3 seeds, paper-size agents.
envs: [rs_lift, rs_stack, ms_faucet, ms_banana, ms_can]
agents: [focus, dreamer, p2e, apt]
controls: [random]            # explore only: uniform random actions (focus/agents/control.py)
seeds: [0, 1, 2]
dense:
  envs: [rs_lift, rs_stack, ms_faucet]
  agents: [focus, dreamer]
probe:
  envs: [rs_lift, rs_stack, ms_faucet, ms_banana, ms_can]
recon:
  envs: [rs_lift, rs_stack, ms_faucet, ms_banana, ms_can]
env_notes: {}
results: results
container: docker://ghcr.io/focus-repro/focus:0.1.0  # built from Dockerfile
reports: reports
resources:
  train: {gpus: 1, mem_mb: 32000, runtime: 2880, threads: 4}
  light: {gpus: 0, mem_mb: 8000, runtime: 60, threads: 1}
