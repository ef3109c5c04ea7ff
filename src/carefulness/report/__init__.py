"""The report's tables and ``summary.md``, computed from the predictions and the robot outcomes.

* :mod:`carefulness.report.tables`: confusion matrices (Fig. 6), Table I, outcomes, anticipation,
  calibration, decisions, per-participant and per-object accuracy.
* :mod:`carefulness.report.summary`: ``summary.md``, every headline number beside the paper's.
"""
