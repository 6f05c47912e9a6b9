# The paper run rehearsed on one node of the paper's class (benchmarks/rehearsal.py): an
# overlay of config/paper.yaml, given after it (--configfile config/paper.yaml
# config/rehearsal.yaml), so that its node, resource requests, protocols, agents and stages
# are the paper run's. What differs: the budget (every job one round of the ten envs), the
# envs that run here without downloaded assets, and one seed.
budget: rehearsal              # run settings: config/budgets/rehearsal.yaml
scale: >-
  REHEARSAL: the paper run's jobs, shapes and resource requests, one round of frames a job;
  a check of the pipeline on a cluster node, not a result.
envs: [rs_lift, rs_stack]
seeds: [0]                     # [0, 1, 2]: the paper's, where the time allows
adapt: {envs: [rs_lift, rs_stack]}
dense: {envs: [rs_lift, rs_stack]}
probe: {envs: [rs_lift, rs_stack]}
recon: {envs: [rs_lift, rs_stack]}
results: results/rehearsal
reports: reports/rehearsal
