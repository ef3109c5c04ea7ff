"""The workflow's stages as functions over files: one module per rule file of ``workflow/rules/``.

* :mod:`~carefulness.pipeline.manifest`: the per-file manifests every stage writes (accepted or
  rejected, with the reason), and strict mode.
* :mod:`~carefulness.pipeline.ingest`: log files -> MCAP trial logs (``ingest.smk``).
* :mod:`~carefulness.pipeline.kinematics`: MCAP -> per-step and per-trial tables (``kinematics.smk``).
* :mod:`~carefulness.pipeline.models`: the training set, the SEDS models, model selection and the
  classifier sweep (``models.smk``).
* :mod:`~carefulness.pipeline.replay`: every trial through the classifiers (``replay.smk``).
* :mod:`~carefulness.pipeline.robot`: the simulated robot handles each cup as decided (``robot.smk``).
* :mod:`~carefulness.pipeline.reports`: figures, tables and ``summary.md`` (``reports.smk``).

Each stage reads the previous stage's files and writes its own atomically. A
bad input file never stops the other trials and is never dropped: it gets a
row, with its reason, in the stage's manifest, and the manifests end up in
``results/ingest/rejected.tsv``. With ``strict: true`` the first bad file is
fatal instead.
"""
