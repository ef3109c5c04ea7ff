# Models: one SEDS dynamical system per label, fitted on the training split;
# Fig. 2 (the data) and Fig. 4 (the data with the learned models).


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
    shell:
        "carefulness fit {input.trials:q} --out-dir {params.out_dir:q} "
        "--settings {params.settings} > {log:q} 2>&1"


rule fig2:
    input:
        trials=f"{RESULTS}/trials.parquet",
        summary=f"{RESULTS}/trial_summary.parquet",
    output:
        png=report(f"{RESULTS}/report/figures/fig2_duration_speed.png", caption="../report/fig2.rst", category="Figures"),
        svg=f"{RESULTS}/report/figures/fig2_duration_speed.svg",
        table=report(f"{RESULTS}/report/fig2_duration_speed.csv", caption="../report/fig2.rst", category="Tables"),
    params:
        code=CODE_VERSION,
        stem=stem_of("png"),
        settings=settings("split"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/fig2.log",
    shell:
        "carefulness figure fig2 --trials {input.trials:q} --summary {input.summary:q} "
        "--out {params.stem:q} --table {output.table:q} --settings {params.settings} > {log:q} 2>&1"


rule fig4:
    input:
        trials=f"{RESULTS}/train.parquet",
        summary=f"{RESULTS}/trial_summary.parquet",
        not_careful=f"{RESULTS}/models/not_careful.json",
        careful=f"{RESULTS}/models/careful.json",
    output:
        png=report(f"{RESULTS}/report/figures/fig4_models.png", caption="../report/fig4.rst", category="Figures"),
        svg=f"{RESULTS}/report/figures/fig4_models.svg",
    params:
        code=CODE_VERSION,
        stem=stem_of("png"),
        models=parent_of("careful"),
        settings=settings("split"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/fig4.log",
    shell:
        "carefulness figure fig4 --trials {input.trials:q} --summary {input.summary:q} "
        "--models {params.models:q} --out {params.stem:q} --settings {params.settings} > {log:q} 2>&1"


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
    shell:
        "carefulness model-selection {input.train:q} -o {output.table:q} --settings {params.settings} > {log:q} 2>&1"
