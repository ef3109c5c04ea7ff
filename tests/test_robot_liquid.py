"""The sphere proxy of the liquid, and pick and place in both modes through simulate_pick_place."""

import mujoco
import numpy as np
import pytest

from carefulness.robot.demo import simulate_pick_place
from carefulness.robot.liquid import LiquidParams, fill_spheres, liquid_body_ids, spilled_fraction
from carefulness.robot.scene import DEFAULT_PLACE_POS, build_scene


def test_fill_levels_and_liquid_at_rest_inside_the_cup():
    assert fill_spheres(0.0) == 0
    lp = LiquidParams()
    assert lp.count() > 0
    scene = build_scene(liquid=lp)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    assert liquid_body_ids(m).size == lp.count()
    assert spilled_fraction(m, d, lp) == 0.0  # settled in the keyframe
    for _ in range(300):
        d.qfrc_applied[scene.arm_dof_adr] = d.qfrc_bias[scene.arm_dof_adr]
        mujoco.mj_step(m, d)
    assert spilled_fraction(m, d, lp) == 0.0
    with pytest.raises(ValueError):
        LiquidParams(fill_fraction=1.5)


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
        assert r.n_spilled > 0 and r.peak_gripper_tilt_deg > 20.0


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
