# Replay: every accepted trial of a participant through the three classifiers
# (per-step tables and one prediction row per trial and classifier).


rule replay:
    input:
        steps=f"{RESULTS}/kinematics/{{participant}}.parquet",
        # the trials the stage must find (none, if every file of the participant was rejected)
        ingest_manifest=f"{RESULTS}/ingest/{{participant}}.tsv",
        kinematics_manifest=f"{RESULTS}/kinematics/{{participant}}.tsv",
        train=f"{RESULTS}/train.parquet",
        not_careful=f"{RESULTS}/models/not_careful.json",
        careful=f"{RESULTS}/models/careful.json",
    output:
        replay=directory(f"{RESULTS}/replay/{{participant}}"),
        predictions=f"{RESULTS}/predictions/{{participant}}.parquet",
    params:
        code=CODE_VERSION,
        models=parent_of("careful"),
        settings=settings("split", "classifier"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/replay/{{participant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/replay/{{participant}}.tsv"
    shell:
        "carefulness stage replay {input.steps:q} --models {params.models:q} --train {input.train:q} "
        "--out-dir {output.replay:q} --predictions {output.predictions:q} "
        "--manifest {input.ingest_manifest:q} --manifest {input.kinematics_manifest:q} "
        "--settings {params.settings} > {log:q} 2>&1"
