# SLURM cluster execution through snakemake-executor-plugin-slurm:
#   snakemake --workflow-profile workflow/profiles/slurm
# Adjust the partition and account to your cluster.
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_partition: "standard"
  runtime: 30
  mem_mb: 4000
  cpus_per_task: 1
set-resources:
  robot:
    runtime: 60
    mem_mb: 2000
