# carefulness: reproduce Duarte et al. (ICDL-EpiRob 2020) from motion-capture logs.
# Thin on purpose: the stages live in workflow/rules/, the logic in src/carefulness/.
from snakemake.utils import min_version, validate

min_version("9.0")


configfile: "workflow/config.yaml"


validate(config, "workflow/schemas/config.schema.yaml")


include: "workflow/rules/common.smk"
include: "workflow/rules/ingest.smk"
include: "workflow/rules/kinematics.smk"
include: "workflow/rules/models.smk"
include: "workflow/rules/replay.smk"
include: "workflow/rules/robot.smk"
include: "workflow/rules/reports.smk"


localrules:
    all,
    trials,
    fold_data,
    rulegraph,
    summary,


rule all:
    input:
        trials=f"{RESULTS}/trials.parquet",
        summary=f"{RESULTS}/trial_summary.parquet",
        rejected=f"{RESULTS}/ingest/rejected.tsv",
        models=expand(f"{RESULTS}/folds/{{fold}}/models/{{label}}.json", fold=FOLD_NAMES, label=["not_careful", "careful"]),
        fig2=f"{RESULTS}/report/figures/fig2_duration_speed.png",
        fig4=f"{RESULTS}/report/figures/fig4_models.png",
        rrd=expand(f"{RESULTS}/rrd/{{participant}}", participant=PARTICIPANT_IDS),
        predictions=f"{RESULTS}/report/predictions.csv",
        fig5=f"{RESULTS}/report/figures/fig5_beliefs.png",
        fig6=f"{RESULTS}/report/figures/fig6_confusion.png",
        table1=f"{RESULTS}/report/table1.md",
        fig3=f"{RESULTS}/report/figures/fig3_pipeline.png",
        summary_md=f"{RESULTS}/report/summary.md",
        headline=f"{RESULTS}/report/headline.csv",
        reality=f"{RESULTS}/report/reality.csv",
    default_target: True
