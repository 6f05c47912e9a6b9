# The exploration study (issue 24): the four agents and the random control exploring rs_lift
# for 30k frames (config/budgets/study.yaml), two seeds, under both protocols; Table 2 and the
# exploration curves only. An overlay of config/config.yaml; its own results and reports
# folders. Resumable across sessions: rerun the same command and each run goes on from its
# last checkpoint (scripts/exploration_study.sh).
budget: study
protocols: [text, code]
scale: >-
  STUDY SCALE: 30k exploration frames on rs_lift, two seeds, small agents, both protocols;
  Table 2's metrics and curves only (no adaptation, dense tasks, probe or offline runs).
envs: [rs_lift]
seeds: [0, 1]
adapt: {envs: []}
dense: {envs: []}
probe: {envs: []}
recon: {envs: []}
offline: null
results: results/study
reports: reports/study
