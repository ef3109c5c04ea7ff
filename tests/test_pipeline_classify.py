"""Tests of carefulness.pipeline.classify: every classifier on TrialInputs, causal for every one of them.

The property the online claim rests on: for EVERY classifier, changing every sample of a test trial after step
t changes no output at or before t: the per-step P(careful) (and so the per-step label), the paper's f_i(x) and
the LLR, and the decision if it was made at or before t. Inputs are generated reaches of a small virtual cohort
(tests/_inputs.py) and real SEDS models fitted on them.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import polars as pl
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _inputs import C, DT, NC, cohort, fit_models
from carefulness.io.tables import polars_schema
from carefulness.pipeline.classify import (
    CLASSIFIERS,
    MODES,
    Hyperparameters,
    TrialInput,
    balanced_accuracy,
    inputs_from,
    output_of,
    run_classifiers,
)
from carefulness.schema import STREAM, TRIALS

TRAIN = {"a": (1.0, 0.03), "b": (1.4, 0.05), "c": (0.75, 0.02)}
TEST = {"e": (0.8, 0.04), "f": (1.2, 0.02)}
#: Settings under which every classifier commits on some test trials before their end (so the decision part of
#: the property is not vacuous: checked below).
HP = Hyperparameters(n_components=2, eps=40.0, paper_commit=0.55, llr_commit=0.8, baseline_C=1.0,
                     baseline_commit=0.6, transfer_C=1.0, transfer_calibration="participant", transfer_commit=0.8)
CT = 0.1


@pytest.fixture(scope="module")
def world():
    train = cohort(TRAIN, 2, seed=0)
    test = cohort(TEST, 2, seed=1)
    models = fit_models(train, n_components=2)
    base = run_classifiers(models, HP, train, test, dt=DT, correlation_time_s=CT)
    return {"train": train, "test": test, "models": models, "base": base}


def test_every_classifier_runs_and_commits_somewhere(world) -> None:
    base = world["base"]
    assert tuple(base) == CLASSIFIERS
    test = world["test"]
    for name, o in base.items():
        assert len(o.p) == len(test)
        for p, tr in zip(o.p, test):
            assert p.shape == (tr.n_steps,) and np.all((p >= 0) & (p <= 1)), name
        early = (o.decision_step >= 0) & (o.decision_step < np.array([t.n_steps - 1 for t in test]))
        assert early.any(), f"{name} never commits before a motion's end: the property would be vacuous"
    assert set(base["paper"].extra) == {"f_not_careful", "f_careful"} and set(base["llr"].extra) == {"llr"}
    # the reference rules always decide: majority at the first step, the thresholds at a crossing or the end
    for name in ("majority", "elapsed_threshold", "peak_speed_threshold"):
        assert (base[name].decision_step >= 0).all(), name
    assert (base["majority"].decision_step == 0).all()


def _mutated(tr: TrialInput, k: int, seed: int) -> TrialInput:
    """The trial with every sample after step k replaced (times still increasing, values plausible)."""
    rng = np.random.default_rng(seed)
    n = tr.n_steps - k - 1
    t, x, xd, pos, sp = (a.copy() for a in (tr.t, tr.x, tr.xdot, tr.position, tr.speed))
    if n > 0:
        t[k + 1:] = t[k] + np.cumsum(rng.uniform(0.002, 0.03, n))
        x[k + 1:] = rng.uniform(0.0, 0.6, n)
        xd[k + 1:] = rng.uniform(-2.0, 0.5, n)
        pos[k + 1:] = pos[k] + np.cumsum(rng.normal(0.0, 0.02, (n, 3)), axis=0)
        sp[k + 1:] = rng.uniform(0.0, 2.0, n)
    return dataclasses.replace(tr, t=t, x=x, xdot=xd, position=pos, speed=sp)


def _check_causal(world, name: str, i: int, k: int, seed: int) -> None:
    test = list(world["test"])
    k = min(k, test[i].n_steps - 1)
    test[i] = _mutated(test[i], k, seed)
    new = run_classifiers(world["models"], HP, world["train"], test, dt=DT, correlation_time_s=CT, which=(name,))[name]
    old = world["base"][name]
    # per-step P(careful), hence the per-step label, up to k
    np.testing.assert_array_equal(new.p[i][: k + 1], old.p[i][: k + 1], err_msg=f"{name}: P(careful) up to {k}")
    for key, arrays in old.extra.items():
        np.testing.assert_array_equal(new.extra[key][i][: k + 1], arrays[i][: k + 1], err_msg=f"{name}: {key}")
    # a decision at or before k stands; none appears at or before k where there was none
    s_old, s_new = int(old.decision_step[i]), int(new.decision_step[i])
    if 0 <= s_old <= k:
        assert (s_new, new.decision_label[i], new.decision_p[i]) == (s_old, old.decision_label[i],
                                                                      old.decision_p[i]), name
    else:
        assert s_new == -1 or s_new > k, (name, s_old, s_new, k)
    # other trials: unchanged. The transfer classifier calibrates a trial with its participant's other trials,
    # so only other participants' trials are bound to be unchanged for it
    for j in range(len(test)):
        if j == i or (name == "transfer" and test[j].participant == test[i].participant):
            continue
        np.testing.assert_array_equal(new.p[j], old.p[j], err_msg=f"{name}: trial {j} moved")
        assert new.decision_step[j] == old.decision_step[j]


@pytest.mark.parametrize("name", CLASSIFIERS)
@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(i=st.integers(0, 7), frac=st.floats(0.0, 1.0), seed=st.integers(0, 2**16))
def test_later_samples_change_nothing_earlier(world, name: str, i: int, frac: float, seed: int) -> None:
    tr = world["test"][i]
    _check_causal(world, name, i, int(frac * (tr.n_steps - 1)), seed)


@pytest.mark.parametrize("name", CLASSIFIERS)
def test_later_samples_change_nothing_earlier_at_each_decision(world, name: str) -> None:
    """At the very step each decision is made, and the step before it: the hardest places for the property."""
    base = world["base"][name]
    for i, s in enumerate(base.decision_step):
        for k in {int(s), max(int(s) - 1, 0), 0}:
            if s >= 0:
                _check_causal(world, name, i, k, seed=17 * i + k)


def test_unlabelled_training_trials_are_ignored(world) -> None:
    half = dataclasses.replace(world["train"][0], label=None, key=("a", "red-cup", "half", "h0"))
    more = run_classifiers(world["models"], HP, [*world["train"], half], world["test"], dt=DT, correlation_time_s=CT)
    for name in CLASSIFIERS:
        for a, b in zip(more[name].p, world["base"][name].p):
            np.testing.assert_array_equal(a, b)
    assert run_classifiers(world["models"], HP, world["train"], [], dt=DT, correlation_time_s=CT) == {}


def test_which_runs_only_those(world) -> None:
    out = run_classifiers(world["models"], HP, world["train"], world["test"], dt=DT, correlation_time_s=CT,
                          which=("llr", "majority"))
    assert set(out) == {"llr", "majority"}
    np.testing.assert_array_equal(out["llr"].p[3], world["base"]["llr"].p[3])


def test_the_classifiers_learn_the_generated_cohort(world) -> None:
    """Careful reaches are slower: the models' classifiers and the transfer classifier beat chance at the end."""
    truth = np.array([1 if t.label == C else 0 for t in world["test"]])
    ba = {n: balanced_accuracy(o.final_label, truth) for n, o in world["base"].items()}
    assert ba["transfer"] >= 0.75 and ba["paper"] >= 0.6 and ba["llr"] >= 0.6, ba
    assert ba["majority"] == 0.5


# -------------------------------------------------------------------------------------------------- pieces by hand


def test_output_of_by_hand() -> None:
    o = output_of([np.array([0.5, 0.7, 0.9, 0.4]), np.array([0.5, 0.5]), np.array([0.2])], 0.8)
    assert o.final_label.tolist() == [0, -1, 0]  # a tie at the end: no label
    assert o.decision_step.tolist() == [2, -1, 0] and o.decision_label.tolist() == [1, -1, 0]
    np.testing.assert_array_equal(o.decision_p, [0.9, np.nan, 0.2])
    # lock-in (hindsight): the step after which the label never changes
    assert o.lock_in.tolist() == [3, 0, 0]
    assert o.extra == {}


def test_balanced_accuracy_by_hand() -> None:
    assert balanced_accuracy(np.array([-1, 0, 1, 1]), np.array([0, 0, 1, 1])) == 0.75  # none counts as wrong
    assert balanced_accuracy(np.array([1, 1, 1]), np.array([1, 1, 0])) == 0.5
    assert balanced_accuracy(np.array([0]), np.array([0])) == 1.0
    assert math.isnan(balanced_accuracy(np.array([]), np.array([])))


def test_hyperparameters_round_trip() -> None:
    hp = Hyperparameters(n_components=6, eps=1.2, transfer_calibration="none")
    d = hp.as_dict()
    assert Hyperparameters.from_dict({**d, "fold": "paper", "selected_by": "x"}) == hp  # extra keys ignored
    with pytest.raises(KeyError):
        Hyperparameters.from_dict({k: v for k, v in d.items() if k != "eps"})


# -------------------------------------------------------------------------------------------------------- inputs_from


def _stream_rows(key, label, n, active, *, t0=0.0) -> list[dict]:
    p, o, c, t = key
    rows = []
    for k in range(n):
        rows.append({"participant": p, "object": o, "condition": c, "trial": t, "label": label, "task": "handover",
                     "synthetic": True, "step": k, "t": t0 + k / 120, "x": 0.4 - 0.01 * k, "xdot": -1.0 - k,
                     "px": 0.1 * k, "py": 0.2, "pz": 1.0 + k, "vx": 0.0, "vy": 0.0, "vz": 0.0, "speed": 0.5 + k,
                     "measured": True, "active": bool(active[k]), "stop_reason": "stop", "target_source": "config"})
    return rows


def test_inputs_from_a_stream_table() -> None:
    A = ("p02", "mug", "full", "2")
    B = ("p01", "mug", "empty", "1")
    H = ("p01", "mug", "half", "1")
    rows = (_stream_rows(A, C, 6, [0, 0, 0, 1, 1, 1], t0=0.0)
            + _stream_rows(B, NC, 4, [0, 0, 0, 0])  # never reached the onset speed: all of it, never dropped
            + _stream_rows(H, None, 3, [0, 1, 1]))
    df = pl.DataFrame(rows, schema=polars_schema(STREAM)).sample(fraction=1.0, shuffle=True, seed=5)
    got = inputs_from(df, "causal")
    assert [g.key for g in got] == sorted([A, B, H])  # sorted by key, whatever the row order
    by = {g.key: g for g in got}
    a = by[A]
    assert (a.label, a.task, a.step0, a.n_steps, a.participant) == (C, "handover", 3, 3, "p02")
    np.testing.assert_allclose(a.t, np.arange(3, 6) / 120)  # times since the recording's start, kept
    np.testing.assert_allclose(a.x, [0.37, 0.36, 0.35])
    np.testing.assert_allclose(a.xdot, [-4.0, -5.0, -6.0])
    np.testing.assert_allclose(a.position, [[0.3, 0.2, 4.0], [0.4, 0.2, 5.0], [0.5, 0.2, 6.0]])
    np.testing.assert_allclose(a.speed, [3.5, 4.5, 5.5])
    b = by[B]
    assert (b.step0, b.n_steps) == (0, 4)
    assert by[H].label is None and by[H].step0 == 1
    assert inputs_from(df.head(0), "causal") == []
    with pytest.raises(ValueError, match="mode must be one of"):
        inputs_from(df, "hindsight")
    assert MODES == ("causal", "offline")


def test_inputs_from_an_offline_table() -> None:
    A = ("p01", "mug", "full", "1")
    rows = [{k: v for k, v in r.items() if k in dict(TRIALS)} for r in _stream_rows(A, C, 5, [0, 0, 1, 1, 1])]
    df = pl.DataFrame(rows, schema=polars_schema(TRIALS)).reverse()
    (a,) = inputs_from(df, "offline")
    assert (a.key, a.step0, a.n_steps) == (A, 0, 5)  # offline: the reach as segmented, every step
    np.testing.assert_allclose(a.t, np.arange(5) / 120)
