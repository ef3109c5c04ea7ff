# Kinematics: segment the reach, de-glitch, smooth, and compute x and xdot;
# then merge every participant's tables and list every rejected file.


rule kinematics:
    input:
        manifest=f"{RESULTS}/ingest/{{participant}}.tsv",
        mcap=f"{RESULTS}/mcap/{{participant}}",
    output:
        steps=f"{RESULTS}/kinematics/{{participant}}.parquet",
        summary=f"{RESULTS}/kinematics/{{participant}}.summary.parquet",
        stream=f"{RESULTS}/kinematics/{{participant}}.stream.parquet",
        manifest=f"{RESULTS}/kinematics/{{participant}}.tsv",
    params:
        code=CODE_VERSION,
        settings=settings("tasks", "ingest", "kinematics", "strict"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/kinematics/{{participant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/kinematics/{{participant}}.tsv"
    shell:
        "carefulness stage kinematics {input.manifest:q} --steps {output.steps:q} "
        "--summary {output.summary:q} --stream {output.stream:q} --manifest {output.manifest:q} "
        "--settings {params.settings} > {log:q} 2>&1"


rule trials:
    input:
        steps=expand(f"{RESULTS}/kinematics/{{participant}}.parquet", participant=PARTICIPANT_IDS),
        summary=expand(f"{RESULTS}/kinematics/{{participant}}.summary.parquet", participant=PARTICIPANT_IDS),
        ingest=expand(f"{RESULTS}/ingest/{{participant}}.tsv", participant=PARTICIPANT_IDS),
        kinematics=expand(f"{RESULTS}/kinematics/{{participant}}.tsv", participant=PARTICIPANT_IDS),
    output:
        trials=f"{RESULTS}/trials.parquet",
        summary=f"{RESULTS}/trial_summary.parquet",
        rejected=report(
            f"{RESULTS}/ingest/rejected.tsv",
            caption="../report/rejected.rst",
            category="Ingest",
        ),
    params:
        code=CODE_VERSION,
        inputs=lambda w, input: repeat_option("--steps", input.steps)
        + " "
        + repeat_option("--summary", input.summary)
        + " "
        + repeat_option("--manifest", list(input.ingest) + list(input.kinematics)),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/trials.log",
    benchmark:
        f"{RESULTS}/benchmarks/trials.tsv"
    shell:
        "carefulness stage collect {params.inputs} "
        "--trials {output.trials:q} --trial-summary {output.summary:q} "
        "--rejected {output.rejected:q} > {log:q} 2>&1"
