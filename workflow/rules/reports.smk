# Report: Table I, the robot outcomes, Fig. 3 (the rule graph), Fig. 7 (the
# setup), and summary.md with every headline number beside the paper's.


rule rulegraph:
    output:
        dot=f"{RESULTS}/report/rulegraph.dot",
    params:
        code=CODE_VERSION,
        snakefile=workflow.main_snakefile,
        logs=LOGS,
        results=results_of,
    conda:
        ENV
    log:
        f"{RESULTS}/logs/rulegraph.log",
    shell:
        "snakemake --snakefile {params.snakefile:q} --rulegraph --forceall --nolock --quiet all "
        "--config logs={params.logs:q} results={params.results:q} > {output.dot:q}.tmp 2> {log:q} "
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
    shell:
        "carefulness report-robot {params.inputs} --rulegraph {input.rulegraph:q} "
        "--out-dir {params.out_dir:q} --settings {params.settings} > {log:q} 2>&1"


rule summary:
    input:
        predictions=f"{RESULTS}/report/predictions.csv",
        confusion=f"{RESULTS}/report/confusion.csv",
        anticipation=f"{RESULTS}/report/anticipation.csv",
        calibration=f"{RESULTS}/report/calibration.csv",
        fig2=f"{RESULTS}/report/fig2_duration_speed.csv",
        table1=f"{RESULTS}/report/table1.csv",
        outcomes=f"{RESULTS}/report/outcomes.csv",
        rejected=f"{RESULTS}/ingest/rejected.tsv",
        not_careful=f"{RESULTS}/models/not_careful.json",
        careful=f"{RESULTS}/models/careful.json",
    output:
        summary=report(f"{RESULTS}/report/summary.md", caption="../report/summary.rst", category="Summary"),
    params:
        code=CODE_VERSION,
        logs=LOGS,
        results=results_of,
    conda:
        ENV
    log:
        f"{RESULTS}/logs/summary.log",
    shell:
        "carefulness summary --results {params.results:q} --logs {params.logs:q} -o {output.summary:q} > {log:q} 2>&1"
