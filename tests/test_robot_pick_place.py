"""robot/pick_place.py: one simulated pick and place, both modes, with the liquid proxy."""

import numpy as np
import pytest

from carefulness.robot.demo import simulate_pick_place
from carefulness.robot.scene import DEFAULT_PLACE_POS


@pytest.fixture(scope="module", params=["careful", "not_careful"])
def full_run(request):
    return simulate_pick_place(request.param, "full", record_every=50)


def test_pick_and_place_delivers_the_cup_upright_in_both_modes(full_run):
    r = full_run
    assert r.cup_error_m < 0.03, r.summary()
    assert r.cup_final_tilt_deg < 10.0
    assert r.n_fallbacks == 0 and r.torque_violations == 0
    assert np.linalg.norm(r.cup_final_pos[:2] - np.array(DEFAULT_PLACE_POS)[:2]) < 0.03


def test_careful_full_cup_spills_nothing_not_careful_spills(full_run):
    r = full_run
    if r.mode == "careful":
        assert r.n_spilled == 0 and r.peak_gripper_tilt_deg < 8.0
    else:
        # The careless transport tilts the full cup past water's spill angle: a clear share spills.
        assert r.spilled_fraction >= 0.15 and r.peak_gripper_tilt_deg > 20.0, r.summary()


def test_empty_cup_never_spills_and_run_is_deterministic():
    a = simulate_pick_place("not_careful", "empty", record_every=100)
    assert a.n_spheres == 0 and a.spilled_fraction == 0.0 and a.placed
    b = simulate_pick_place("not_careful", "empty", record_every=100)
    assert a.cup_final_pos.tolist() == b.cup_final_pos.tolist()
    assert np.array_equal(a.track.joint_torque, b.track.joint_torque)


def test_record_demo_writes_a_recording(tmp_path):
    from carefulness.robot.demo import record_demo

    out = tmp_path / "demo.rrd"
    res = record_demo(out, record_every=100)
    assert out.stat().st_size > 10_000
    assert res["careful"].placed and res["not_careful"].placed


def test_half_full_cup_does_not_spill_in_either_mode():
    for mode in ("careful", "not_careful"):
        r = simulate_pick_place(mode, "half", with_track=False)
        assert r.placed and r.n_spilled == 0, r.summary()


@pytest.mark.parametrize("dx", [-0.05, 0.0, 0.05])
@pytest.mark.parametrize("dy", [-0.05, 0.0, 0.05])
def test_careful_full_cup_spills_nothing_across_the_pick_region(dx, dy):
    from carefulness.robot.scene import DEFAULT_CUP_POS

    cup = (DEFAULT_CUP_POS[0] + dx, DEFAULT_CUP_POS[1] + dy, DEFAULT_CUP_POS[2])
    r = simulate_pick_place("careful", "full", cup, with_track=False)
    assert r.placed and r.n_spilled == 0, r.summary()


def test_a_run_does_not_depend_on_earlier_runs():
    from carefulness.robot.demo import clear_cache

    clear_cache()
    a = simulate_pick_place("careful", "full", (0.78, -0.12, 0.4), with_track=False)
    simulate_pick_place("not_careful", "full", with_track=False)
    simulate_pick_place("careful", "empty", (0.82, -0.18, 0.4), with_track=False)
    b = simulate_pick_place("careful", "full", (0.78, -0.12, 0.4), with_track=False)
    assert a.cup_final_pos.tolist() == b.cup_final_pos.tolist()
    assert (a.peak_cup_tilt_deg, a.n_spilled, a.peak_cup_acc_m_s2) == (b.peak_cup_tilt_deg, b.n_spilled, b.peak_cup_acc_m_s2)
    assert a.controller_time_s > 0 and a.physics_time_s > 0
    assert a.controller_time_s + a.physics_time_s <= a.wall_time_s
