# Local execution (the default when running `snakemake` in the repository).
cores: 2
printshellcmds: false
rerun-incomplete: true
