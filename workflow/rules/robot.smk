# Robot: after each trial the simulated iiwa picks and places the cup in the
# mode the classifier decided; one Rerun recording per trial.


rule robot:
    input:
        replay=f"{RESULTS}/replay/{{participant}}",
        predictions=f"{RESULTS}/predictions/{{participant}}.parquet",
    output:
        rrd=directory(f"{RESULTS}/rrd/{{participant}}"),
        outcomes=f"{RESULTS}/robot/{{participant}}.parquet",
    params:
        code=CODE_VERSION,
        settings=settings("robot", "conditions", "objects"),
    conda:
        ENV
    log:
        f"{RESULTS}/logs/robot/{{participant}}.log",
    benchmark:
        f"{RESULTS}/benchmarks/robot/{{participant}}.tsv"
    shell:
        "carefulness stage robot {input.replay:q} --predictions {input.predictions:q} "
        "--rrd-dir {output.rrd:q} --outcomes {output.outcomes:q} --settings {params.settings} > {log:q} 2>&1"
