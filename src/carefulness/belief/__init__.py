"""Online classification of a motion as *careful* or *not careful*.

Units throughout: ``x`` [m] (distance to the target), ``xdot`` [m/s], time
[s], step ``dt`` [s]. Labels are ordered ``("not_careful", "careful")``, the
same order as the models; a label is an index into that tuple, ``-1`` meaning
*no leader* (an exact tie, or padding).

Three classifiers with one interface (``step``/``reset``/``run_trial`` for
one trial at a time, ``replay_batch`` for many; results as
:class:`TrialResult` / :class:`BatchResult`), so the report compares them on
the same trials:

* :class:`PaperClassifier` (:mod:`.paper`): Duarte et al. 2020, Eq. 3 (after
  Khoramshahi and Billard 2019), belief adaptation with winner-take-all.
  Streaming and batched replay over one implementation of the rule
  (:mod:`.rule`).
* :class:`SequentialLLRClassifier` (:mod:`.llr`): accumulated log-likelihood
  ratio of ``xdot`` given ``x`` under the two models' conditional densities,
  with a threshold for a sequential decision (beyond the paper).
* :class:`PrefixFeatureBaseline` (:mod:`.baseline`): logistic regression on
  features of the motion observed so far (beyond the paper).

And evaluation helpers (:mod:`.evaluation`, :mod:`.results`):
:func:`lock_in_step`, :func:`leader_labels`, :func:`decision_step_distribution`,
:func:`anticipation_curve`, :func:`brier_score`, :func:`reliability_table`,
:func:`calibration`.

Models follow the :class:`DSModel` protocol (``predict`` = the GMR mean
velocity ``f_i(x)``, ``conditional_logpdf`` = ``log p(xdot | x)``). A model
that also has ``gmr_params()`` (see :class:`GMRParams`) is evaluated through
the fast 1-D GMR :class:`carefulness.ds.gmr.GMR1D`; that path is checked
against ``predict`` / ``conditional_logpdf`` when the classifier is built and
dropped (with a warning) if they disagree (:mod:`.model`).

This package does no file I/O.
"""

from carefulness.belief.baseline import PREFIX_FEATURES, PrefixFeatureBaseline, prefix_features
from carefulness.belief.evaluation import (
    AnticipationCurve,
    anticipation_curve,
    brier_score,
    calibration,
    decision_step_distribution,
    reliability_table,
)
from carefulness.belief.llr import DEFAULT_CORRELATION_TIME_S, SequentialLLRClassifier, ess_weight
from carefulness.belief.model import DSModel
from carefulness.belief.paper import PaperClassifier
from carefulness.belief.results import BatchResult, TrialResult, leader_labels, lock_in_step
from carefulness.ds.gmr import GMRParams

__all__ = [
    "DEFAULT_CORRELATION_TIME_S",
    "PREFIX_FEATURES",
    "AnticipationCurve",
    "BatchResult",
    "DSModel",
    "GMRParams",
    "PaperClassifier",
    "PrefixFeatureBaseline",
    "SequentialLLRClassifier",
    "TrialResult",
    "anticipation_curve",
    "brier_score",
    "calibration",
    "decision_step_distribution",
    "ess_weight",
    "leader_labels",
    "lock_in_step",
    "prefix_features",
    "reliability_table",
]
