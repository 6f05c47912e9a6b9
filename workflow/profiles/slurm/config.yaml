# SLURM profile: every rule is a SLURM job. Run from the orchestrator environment
# (requirements/orchestrator.txt), with the project's image for every job:
#   snakemake --profile workflow/profiles/slurm --sdm apptainer --apptainer-args "--nv" \
#       --configfile config/paper.yaml
# (--nv exposes the GPU and its EGL/Vulkan driver libraries inside the container.)
# Preempted or failed jobs are requeued or retried; a rerun resumes incomplete training jobs
# from their checkpoints (training rules declare only summary.json).
executor: slurm
jobs: 200
retries: 2
rerun-incomplete: true
slurm-requeue: true
latency-wait: 120
keep-going: true
printshellcmds: true
# Keep every job's SLURM log. Without this the executor deletes the logs of successful jobs and
# then every empty folder under .snakemake/slurm_logs, at the exit of any Snakemake run with
# this executor in the checkout (a dry run too): a pending job's folder with it, so that the
# job dies at launch ("Could not open stdout file", signal 53).
slurm-keep-successful-logs: true
default-resources:
  slurm_partition: gpu          # set to your cluster's partition
  slurm_account: ""             # set if your cluster needs one
  runtime: 60
  mem_mb: 4000
