# The local single-node cluster of scripts/local_slurm.sh: only what differs from
# workflow/profiles/slurm, given after it as the workflow profile (which Snakemake applies
# last, one option at a time: default-resources is one option, so all of it is here):
#   snakemake --profile workflow/profiles/slurm --workflow-profile workflow/profiles/slurm-local \
#       --configfile config/ci.yaml
default-resources:
  slurm_partition: local
  slurm_account: focus
  runtime: 60
  mem_mb: 4000
# One node of this machine's cores: a training job asks for its envs' cores (1 at the ci
# budget's serial loop; more with a pool than the node has), capped here as `--cores` caps
# them locally.
max-threads: 2
# The SLURM controller's own polls, not a shared filesystem's delay: outputs are local.
latency-wait: 5
# The first status check 5 s after a submission, not the executor's 40 s (its interval then
# grows by 10 s per check that finds nothing finished, and starts over when one does): here
# jobs take seconds and the controller is this machine.
slurm-init-seconds-before-status-checks: 5
