"""Tests of carefulness.bench.controller: the control-step benchmark (one round, a short stress run)."""

from __future__ import annotations

import pytest

from carefulness.bench import controller as bench


@pytest.fixture(scope="module")
def out():
    return bench.run(n_steps=600, seed=1, repeats=1)


def test_the_control_step_is_timed_against_mj_step_of_the_same_loop(out):
    c = out["control_step"]
    assert c["control_step_median_us"] > 0 and c["mj_step_median_us"] > 0
    assert c["control_step_over_mj_step"] == pytest.approx(c["control_step_median_us"] / c["mj_step_median_us"])
    assert c["control_step_p99_us"] >= c["control_step_median_us"]
    # the task's runs: both modes, both fills; every step's QP solved, no torque above its limit
    runs = out["rounds"][0]["task"]
    assert sorted((r["mode"], r["fill"]) for r in runs) == sorted(
        (m, f) for m in ("careful", "not_careful") for f in ("full", "empty"))
    assert all(r["torque_violations"] == 0 and r["n_fallbacks"] == 0 for r in runs)
    # a full cup spills only when carried carelessly (the same outcomes with or without the shortcut)
    fast = {(r["mode"], r["fill"]): r["spilled_fraction"] for r in runs}
    slow = {(r["mode"], r["fill"]): r["spilled_fraction"] for r in out["rounds"][0]["task_proxsuite_every_step"]}
    assert fast == slow and fast[("careful", "full")] == 0.0 and fast[("not_careful", "full")] > 0.0


def test_proxsuite_every_step_is_the_comparison(out):
    assert out["control_step_proxsuite_every_step"]["proxsuite_share"] == 1.0
    assert out["control_step"]["proxsuite_share"] < 0.1  # the shortcut: most steps need no ProxSuite call
    s = out["stress_random_targets"]
    assert 0.0 <= s["unconstrained_share"] <= 1.0 and s["baseline_rnea_us"] > 0
    assert out["liquid"]["mj_step_full_over_empty"] > 1.0  # the spheres cost physics time


def test_the_json_carries_the_machine(out):
    m = out["machine"]
    assert m["cores"] >= 1 and m["packages"]["mujoco"] and len(m["load_average_start"]) == 3


def test_the_fixed_state_baseline_repeats_the_same_work(out):
    # the floor under the task's p99: the same step at one state, giving the same torques every call
    r = out["rounds"][0]["fixed_state"]
    assert r["same_answer_every_call"] and r["n_steps"] == 600
    f = out["fixed_state"]
    assert 0 < f["control_step_median_us"] <= f["control_step_p99_us"]
    assert f["p99_over_median"] == pytest.approx(r["p99_over_median"])
