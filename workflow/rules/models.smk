# Models: the training set, one SEDS dynamical system per label fitted on it,
# and the evidence for the settings (model selection, the classifier sweep),
# all from the training split only.

TRAIN_PARTICIPANTS = [p for p in config["split"]["train"]["participants"] if p in PARTICIPANT_IDS]


rule train_set:
    input:
        steps=expand(f"{RESULTS}/kinematics/{{participant}}.parquet", participant=TRAIN_PARTICIPANTS),
    output:
        train=f"{RESULTS}/train.parquet",
    params:
        code=CODE_VERSION,
        settings=settings("split"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/train_set.log",
    benchmark:
        f"{RESULTS}/benchmarks/train_set.tsv"
    shell:
        "carefulness stage train-set {input.steps:q} -o {output.train:q} --settings {params.settings} > {log:q} 2>&1"


rule fit:
    input:
        trials=f"{RESULTS}/train.parquet",
    output:
        not_careful=f"{RESULTS}/models/not_careful.json",
        careful=f"{RESULTS}/models/careful.json",
    params:
        code=CODE_VERSION,
        out_dir=parent_of("careful"),
        settings=settings("split", "models", "seed"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/fit.log",
    benchmark:
        f"{RESULTS}/benchmarks/fit.tsv"
    shell:
        "carefulness stage fit {input.trials:q} --out-dir {params.out_dir:q} "
        "--settings {params.settings} > {log:q} 2>&1"


rule model_selection:
    input:
        train=f"{RESULTS}/train.parquet",
    output:
        table=report(f"{RESULTS}/report/model_selection.csv", caption="../report/model_selection.rst", category="Tables"),
    params:
        code=CODE_VERSION,
        settings=settings("models", "seed"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/model_selection.log",
    benchmark:
        f"{RESULTS}/benchmarks/model_selection.tsv"
    shell:
        "carefulness stage model-selection {input.train:q} -o {output.table:q} --settings {params.settings} > {log:q} 2>&1"


rule sweep:
    input:
        train=f"{RESULTS}/train.parquet",
        not_careful=f"{RESULTS}/models/not_careful.json",
        careful=f"{RESULTS}/models/careful.json",
    output:
        sweep=report(f"{RESULTS}/report/classifier_sweep.csv", caption="../report/sweep.rst", category="Tables"),
    params:
        code=CODE_VERSION,
        models=parent_of("careful"),
        settings=settings("split", "classifier"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/sweep.log",
    benchmark:
        f"{RESULTS}/benchmarks/sweep.tsv"
    shell:
        "carefulness stage sweep --models {params.models:q} --train {input.train:q} -o {output.sweep:q} "
        "--settings {params.settings} > {log:q} 2>&1"
