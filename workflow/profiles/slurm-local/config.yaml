# The local single-node cluster of scripts/local_slurm.sh: only what differs from
# workflow/profiles/slurm, given after it as the workflow profile (which Snakemake applies
# last, one option at a time: default-resources is one option, so all of it is here):
#   snakemake --profile workflow/profiles/slurm --workflow-profile workflow/profiles/slurm-local \
#       --configfile config/ci.yaml
# Jobs ask for what they would on a cluster: started with `--node config/paper.yaml` (as
# .ci/run does), the node is of the paper's class, and a job larger than it is refused at
# sbatch; a pipeline config that declares its node (config/paper.yaml) refuses it first.
default-resources:
  slurm_partition: local
  slurm_account: focus
  runtime: 60
  mem_mb: 4000
# The SLURM controller's own polls, not a shared filesystem's delay: outputs are local.
latency-wait: 5
# The first status check 5 s after a submission, not the executor's 40 s (its interval then
# grows by 10 s per check that finds nothing finished, and starts over when one does): here
# jobs take seconds and the controller is this machine.
slurm-init-seconds-before-status-checks: 5
