# The default profile: snakemake loads it for every run from the project root
# (`./run workflow`, or plain `snakemake`: it finds workflow/Snakefile, and
# workflow/profiles/default beside it). Command-line options win over these.
cores: 2
printshellcmds: false
# A run killed in the middle (SIGKILL, a power loss) leaves incomplete outputs
# behind; the next run redoes those jobs instead of stopping.
rerun-incomplete: true
# A failed job's log (its one `error: ...` line) is printed on the terminal,
# not only under results/logs/.
show-failed-logs: true
