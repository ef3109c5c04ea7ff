# Replay: every accepted trial through the three classifiers; the robot
# handles the cup as decided, one Rerun recording per trial; the classifier reports (Fig. 5, Fig. 6, anticipation).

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
    shell:
        "carefulness train-set {input.steps:q} -o {output.train:q} --settings {params.settings} > {log:q} 2>&1"


rule replay:
    input:
        steps=f"{RESULTS}/kinematics/{{participant}}.parquet",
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
    shell:
        "carefulness replay {input.steps:q} --models {params.models:q} --train {input.train:q} "
        "--out-dir {output.replay:q} --predictions {output.predictions:q} "
        "--settings {params.settings} > {log:q} 2>&1"


rule robot:
    input:
        replay=f"{RESULTS}/replay/{{participant}}",
        predictions=f"{RESULTS}/predictions/{{participant}}.parquet",
    output:
        rrd=directory(f"{RESULTS}/rrd/{{participant}}"),
        outcomes=f"{RESULTS}/robot/{{participant}}.parquet",
    params:
        code=CODE_VERSION,
        settings=settings("robot"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/robot/{{participant}}.log",
    shell:
        "carefulness robot replay {input.replay:q} --predictions {input.predictions:q} "
        "--rrd-dir {output.rrd:q} --outcomes {output.outcomes:q} --settings {params.settings} > {log:q} 2>&1"


rule report_classifiers:
    input:
        predictions=expand(f"{RESULTS}/predictions/{{participant}}.parquet", participant=PARTICIPANT_IDS),
        replay=expand(f"{RESULTS}/replay/{{participant}}", participant=PARTICIPANT_IDS),
    output:
        predictions=report(f"{RESULTS}/report/predictions.csv", caption="../report/predictions.rst", category="Tables"),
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
    params:
        code=CODE_VERSION,
        inputs=lambda w, input: repeat_option("--predictions", input.predictions)
        + " "
        + repeat_option("--replay", input.replay),
        out_dir=parent_of("predictions"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/report_classifiers.log",
    shell:
        "carefulness report-classifiers {params.inputs} --out-dir {params.out_dir:q} > {log:q} 2>&1"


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
    shell:
        "carefulness sweep --models {params.models:q} --train {input.train:q} -o {output.sweep:q} "
        "--settings {params.settings} > {log:q} 2>&1"
