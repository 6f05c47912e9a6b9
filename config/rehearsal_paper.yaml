# The rehearsal's paper-size explore jobs: given after config/paper.yaml and
# config/rehearsal.yaml, one explore job per agent at the paper's model size, on rs_lift under
# `text`; benchmarks/rehearsal.py asks for those jobs only, and requeues each after its
# first checkpoint.
budget: rehearsal_paper        # run settings: config/budgets/rehearsal_paper.yaml
envs: [rs_lift]
protocols: [text]
results: results/rehearsal_paper
reports: reports/rehearsal_paper
adapt: {envs: []}
dense: {envs: []}
probe: {envs: []}
recon: {envs: []}
controls: []
