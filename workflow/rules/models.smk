# Models: per fold (the paper's split; leave-one-participant-out), the training
# set, every setting selected by leave-one-participant-out over the fold's
# training participants only, and one SEDS dynamical system per label.


def fold_tables(kind):
    """input: the kinematics tables (kind: steps or stream) of a fold's training participants only."""
    suffix = {"steps": "parquet", "stream": "stream.parquet"}[kind]

    def get(wildcards):
        return [f"{RESULTS}/kinematics/{p}.{suffix}" for p in FOLDS[wildcards.fold].participants]

    return get


def fold_spec(wildcards):
    """params: the fold's training participants (and objects) as CLI options."""
    f = FOLDS[wildcards.fold]
    out = repeat_option("--participant", f.participants)
    if f.objects is not None:
        out += " " + repeat_option("--object", f.objects)
    return out


rule fold_data:
    input:
        steps=fold_tables("steps"),
        streams=fold_tables("stream"),
    output:
        train=f"{RESULTS}/folds/{{fold}}/train.parquet",
        stream=f"{RESULTS}/folds/{{fold}}/train_stream.parquet",
    params:
        code=CODE_VERSION,
        spec=fold_spec,
        inputs=lambda w, input: repeat_option("--steps", input.steps) + " " + repeat_option("--stream", input.streams),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/fold_data/{{fold}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/fold_data/{{fold}}.tsv"
    shell:
        "carefulness stage fold-data {wildcards.fold} {params.spec} {params.inputs} "
        "-o {output.train:q} --stream-out {output.stream:q} > {log:q} 2>&1"


rule fit:
    input:
        train=f"{RESULTS}/folds/{{fold}}/train.parquet",
        stream=f"{RESULTS}/folds/{{fold}}/train_stream.parquet",
    output:
        not_careful=f"{RESULTS}/folds/{{fold}}/models/not_careful.json",
        careful=f"{RESULTS}/folds/{{fold}}/models/careful.json",
        selection=f"{RESULTS}/folds/{{fold}}/selection.json",
        scores=f"{RESULTS}/folds/{{fold}}/selection.csv",
    params:
        code=CODE_VERSION,
        spec=fold_spec,
        out_dir=parent_of("selection"),
        settings=settings("seed", "models", "classifier", "selection"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/fit/{{fold}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/fit/{{fold}}.tsv"
    shell:
        "carefulness stage fit {wildcards.fold} {params.spec} --train {input.train:q} --stream {input.stream:q} "
        "--out-dir {params.out_dir:q} --settings {params.settings} > {log:q} 2>&1"
