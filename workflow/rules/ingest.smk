# Ingest: parse, validate and convert every log file into one MCAP trial log.
# One job per participant (one Python start for all its files).


rule ingest:
    input:
        logs=participant_files,
    output:
        mcap=directory(f"{RESULTS}/mcap/{{participant}}"),
        manifest=f"{RESULTS}/ingest/{{participant}}.tsv",
    params:
        code=CODE_VERSION,
        logs=LOGS,
        task=lambda w: task_of(w.participant),
        synthetic=lambda w: synthetic_flag(w.participant),
        settings=settings("conditions", "tasks", "ingest", "strict"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/ingest/{{participant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/ingest/{{participant}}.tsv"
    shell:
        "carefulness stage ingest {wildcards.participant:q} --logs {params.logs:q} "
        "--task {params.task} {params.synthetic} "
        "--out-dir {output.mcap:q} --manifest {output.manifest:q} "
        "--settings {params.settings} > {log:q} 2>&1"
