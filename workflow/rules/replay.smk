# Replay: every accepted trial of a participant through every classifier, for
# the paper's fold and the participant's leave-one-participant-out fold, in
# causal mode (what a robot knows at each step) and offline (hindsight).


def fold_inputs(wildcards):
    """input: the selection and models of every fold that predicts the participant."""
    out = []
    for f in folds_of(wildcards.participant):
        out += [f"{f}/selection.json", f"{f}/models/not_careful.json", f"{f}/models/careful.json",
                f"{f}/train.parquet", f"{f}/train_stream.parquet"]
    return out


rule replay:
    input:
        steps=f"{RESULTS}/kinematics/{{participant}}.parquet",
        stream=f"{RESULTS}/kinematics/{{participant}}.stream.parquet",
        # the trials the stage must find (none, if every file of the participant was rejected)
        ingest_manifest=f"{RESULTS}/ingest/{{participant}}.tsv",
        kinematics_manifest=f"{RESULTS}/kinematics/{{participant}}.tsv",
        folds=fold_inputs,
    output:
        replay=directory(f"{RESULTS}/replay/{{participant}}"),
        predictions=f"{RESULTS}/predictions/{{participant}}.parquet",
        anticipation=f"{RESULTS}/predictions/{{participant}}.anticipation.parquet",
    params:
        code=CODE_VERSION,
        folds=lambda w: repeat_option("--fold", folds_of(w.participant)),
        settings=settings("split", "classifier"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/replay/{{participant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/replay/{{participant}}.tsv"
    shell:
        "carefulness stage replay {input.steps:q} --stream {input.stream:q} {params.folds} "
        "--out-dir {output.replay:q} --predictions {output.predictions:q} "
        "--anticipation {output.anticipation:q} "
        "--manifest {input.ingest_manifest:q} --manifest {input.kinematics_manifest:q} "
        "--settings {params.settings} > {log:q} 2>&1"
