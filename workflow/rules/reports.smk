# Reports: Fig. 2 and Fig. 4 (the data and the models), the classifier reports
# (Fig. 5, Fig. 6, anticipation), Table I and the robot outcomes, Fig. 3 (the
# rule graph), Fig. 7 (the setup), and summary.md with every headline number
# beside the paper's.


rule fig2:
    input:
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
    benchmark:
        f"{RESULTS}/benchmarks/fig2.tsv"
    shell:
        "carefulness stage fig2 --summary {input.summary:q} "
        "--out {params.stem:q} --table {output.table:q} --settings {params.settings} > {log:q} 2>&1"


rule reality:
    input:
        summary=f"{RESULTS}/trial_summary.parquet",
    output:
        table=report(f"{RESULTS}/report/reality.csv", caption="../report/reality.rst", category="Tables"),
        markdown=f"{RESULTS}/report/reality.md",
    params:
        code=CODE_VERSION,
    conda:
        ENV
    log:
        f"{RESULTS}/logs/reality.log",
    benchmark:
        f"{RESULTS}/benchmarks/reality.tsv"
    shell:
        "carefulness stage reality --summary {input.summary:q} -o {output.table:q} "
        "--markdown {output.markdown:q} > {log:q} 2>&1"


rule fig4:
    input:
        trials=f"{RESULTS}/folds/paper/train.parquet",
        summary=f"{RESULTS}/trial_summary.parquet",
        not_careful=f"{RESULTS}/folds/paper/models/not_careful.json",
        careful=f"{RESULTS}/folds/paper/models/careful.json",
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
    benchmark:
        f"{RESULTS}/benchmarks/fig4.tsv"
    shell:
        "carefulness stage fig4 --trials {input.trials:q} --summary {input.summary:q} "
        "--models {params.models:q} --out {params.stem:q} --settings {params.settings} > {log:q} 2>&1"


rule report_classifiers:
    input:
        predictions=expand(f"{RESULTS}/predictions/{{participant}}.parquet", participant=PARTICIPANT_IDS),
        anticipation=expand(f"{RESULTS}/predictions/{{participant}}.anticipation.parquet", participant=PARTICIPANT_IDS),
        replay=expand(f"{RESULTS}/replay/{{participant}}", participant=PARTICIPANT_IDS),
        selection=expand(f"{RESULTS}/folds/{{fold}}/selection.json", fold=FOLD_NAMES),
        scores=expand(f"{RESULTS}/folds/{{fold}}/selection.csv", fold=FOLD_NAMES),
    output:
        predictions=report(f"{RESULTS}/report/predictions.csv", caption="../report/predictions.rst", category="Tables"),
        headline=report(f"{RESULTS}/report/headline.csv", caption="../report/headline.rst", category="Tables"),
        confusion=report(f"{RESULTS}/report/confusion.md", caption="../report/fig6.rst", category="Tables"),
        confusion_csv=f"{RESULTS}/report/confusion.csv",
        fig6=report(f"{RESULTS}/report/figures/fig6_confusion.png", caption="../report/fig6.rst", category="Figures"),
        fig6_svg=f"{RESULTS}/report/figures/fig6_confusion.svg",
        fig5=report(f"{RESULTS}/report/figures/fig5_beliefs.png", caption="../report/fig5.rst", category="Figures"),
        fig5_svg=f"{RESULTS}/report/figures/fig5_beliefs.svg",
        anticipation=report(f"{RESULTS}/report/anticipation.csv", caption="../report/anticipation.rst", category="Tables"),
        anticipation_png=report(f"{RESULTS}/report/figures/anticipation.png", caption="../report/anticipation.rst", category="Figures"),
        anticipation_svg=f"{RESULTS}/report/figures/anticipation.svg",
        calibration=report(f"{RESULTS}/report/calibration.csv", caption="../report/calibration.rst", category="Tables"),
        reliability=f"{RESULTS}/report/reliability.csv",
        decisions=report(f"{RESULTS}/report/decisions.csv", caption="../report/decisions.rst", category="Tables"),
        by_participant=report(f"{RESULTS}/report/by_participant.csv", caption="../report/groups.rst", category="Tables"),
        by_object=report(f"{RESULTS}/report/by_object.csv", caption="../report/groups.rst", category="Tables"),
        hyperparameters=report(f"{RESULTS}/report/hyperparameters.csv", caption="../report/selection.rst", category="Tables"),
        selection=report(f"{RESULTS}/report/selection.csv", caption="../report/selection.rst", category="Tables"),
    params:
        code=CODE_VERSION,
        inputs=lambda w, input: repeat_option("--predictions", input.predictions)
        + " "
        + repeat_option("--anticipation", input.anticipation)
        + " "
        + repeat_option("--replay", input.replay)
        + " "
        + repeat_option("--fold", [os.path.dirname(f) for f in input.selection]),
        out_dir=parent_of("predictions"),
        settings=settings("seed", "evaluation"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/report_classifiers.log",
    benchmark:
        f"{RESULTS}/benchmarks/report_classifiers.tsv"
    shell:
        "carefulness stage report-classifiers {params.inputs} --out-dir {params.out_dir:q} "
        "--settings {params.settings} > {log:q} 2>&1"


rule rulegraph:
    output:
        dot=temp(f"{RESULTS}/report/rulegraph.dot"),
    params:
        code=CODE_VERSION,
        snakefile=workflow.main_snakefile,
        logs=LOGS,
        results=results_of,
        # the run's other overrides, so the rule graph's snakemake reads the same config
        config=child_config_args(),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/rulegraph.log",
    shell:
        "snakemake --snakefile {params.snakefile:q} --rulegraph --forceall --nolock --quiet all "
        "--config logs={params.logs:q} results={params.results:q} {params.config} > {output.dot:q}.tmp 2> {log:q} "
        "&& mv {output.dot:q}.tmp {output.dot:q}"


rule report_robot:
    input:
        predictions=expand(f"{RESULTS}/predictions/{{participant}}.parquet", participant=PARTICIPANT_IDS),
        outcomes=expand(f"{RESULTS}/robot/{{participant}}.parquet", participant=PARTICIPANT_IDS),
        rulegraph=f"{RESULTS}/report/rulegraph.dot",
    output:
        table1=report(f"{RESULTS}/report/table1.md", caption="../report/table1.rst", category="Tables"),
        table1_csv=f"{RESULTS}/report/table1.csv",
        outcomes=report(f"{RESULTS}/report/outcomes.md", caption="../report/outcomes.rst", category="Tables"),
        outcomes_csv=f"{RESULTS}/report/outcomes.csv",
        per_trial=report(f"{RESULTS}/report/robot_outcomes.csv", caption="../report/outcomes.rst", category="Tables"),
        fig3=report(f"{RESULTS}/report/figures/fig3_pipeline.png", caption="../report/fig3.rst", category="Figures"),
        fig3_svg=f"{RESULTS}/report/figures/fig3_pipeline.svg",
        fig7=report(f"{RESULTS}/report/figures/fig7_setup.png", caption="../report/fig7.rst", category="Figures"),
    params:
        code=CODE_VERSION,
        inputs=lambda w, input: repeat_option("--predictions", input.predictions)
        + " "
        + repeat_option("--outcomes", input.outcomes),
        out_dir=parent_of("table1"),
        settings=settings("robot"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/report_robot.log",
    benchmark:
        f"{RESULTS}/benchmarks/report_robot.tsv"
    shell:
        "carefulness stage report-robot {params.inputs} --rulegraph {input.rulegraph:q} "
        "--out-dir {params.out_dir:q} --settings {params.settings} > {log:q} 2>&1"


rule summary:
    input:
        predictions=f"{RESULTS}/report/predictions.csv",
        anticipation=f"{RESULTS}/report/anticipation.csv",
        calibration=f"{RESULTS}/report/calibration.csv",
        fig2=f"{RESULTS}/report/fig2_duration_speed.csv",
        headline=f"{RESULTS}/report/headline.csv",
        hyperparameters=f"{RESULTS}/report/hyperparameters.csv",
        decisions=f"{RESULTS}/report/decisions.csv",
        table1=f"{RESULTS}/report/table1.csv",
        outcomes=f"{RESULTS}/report/outcomes.csv",
        reality=f"{RESULTS}/report/reality.csv",
        rejected=f"{RESULTS}/ingest/rejected.tsv",
        not_careful=f"{RESULTS}/folds/paper/models/not_careful.json",
        careful=f"{RESULTS}/folds/paper/models/careful.json",
    output:
        summary=report(f"{RESULTS}/report/summary.md", caption="../report/summary.rst", category="Summary"),
    params:
        code=CODE_VERSION,
        logs=LOGS,
        results=results_of,
        settings=settings("evaluation"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/summary.log",
    benchmark:
        f"{RESULTS}/benchmarks/summary.tsv"
    shell:
        "carefulness stage summary --results {params.results:q} --logs {params.logs:q} -o {output.summary:q} "
        "--settings {params.settings} > {log:q} 2>&1"
