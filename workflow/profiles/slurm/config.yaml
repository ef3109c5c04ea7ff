# SLURM cluster execution through snakemake-executor-plugin-slurm:
#   snakemake --workflow-profile workflow/profiles/slurm
# Point it at your cluster here (README "Running on a SLURM cluster"): the
# partition, the account to charge (slurm_account; or pass --slurm-no-account
# where jobs need none), and per-rule resources. tests/test_slurm.py runs it on
# a single-node cluster whose partition is called "standard".
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
retries: 1
default-resources:
  slurm_partition: "standard"
  # slurm_account: "my_lab"
  runtime: 30
  mem_mb: 4000
  cpus_per_task: 1
set-resources:
  robot:
    runtime: 60
    mem_mb: 2000
