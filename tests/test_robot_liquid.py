"""The sphere proxy of the liquid, and pick and place in both modes through simulate_pick_place."""

import mujoco
import numpy as np
import pytest

from carefulness.robot.demo import simulate_pick_place
from carefulness.robot.liquid import LiquidParams, fill_spheres, liquid_body_ids, spilled_fraction, spilled_mask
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
    # A sphere beside the cup, or fallen past the outside of its wall, has spilled.
    ids = liquid_body_ids(m)
    cup = m.body("cup").id
    q = d.qpos.copy()
    for k, off in ((0, (0.06, 0.0, 0.0)), (1, (0.037, 0.0, -0.05))):
        adr = [m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] == ids[k]]
        d.qpos[adr] = np.asarray(off) + d.xpos[cup] - m.body_pos[ids[k]]
    mujoco.mj_forward(m, d)
    assert spilled_mask(m, d, lp).tolist() == [True, True] + [False] * (lp.count() - 2)
    d.qpos[:] = q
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


def test_static_spill_tilt_is_near_water_at_90_percent():
    # Water at 90 % fill in this cup spills at atan(9.4 mm / 35 mm) ~ 15 deg held still.
    from carefulness.robot.liquid import static_spill_tilt

    tilt = static_spill_tilt(LiquidParams(), step_deg=1.0, hold_s=0.2, max_deg=30.0)
    assert 12.0 <= tilt <= 20.0, tilt
    # Each sphere stands for 1/n of the water: its cone's slope is the tilt at which water has lost
    # that share (the first one: water's own spill angle).
    slopes = np.degrees(LiquidParams().slopes())
    assert abs(slopes[0] - np.degrees(np.arctan(9.4 / 35.0))) < 0.1 and np.all(np.diff(slopes) > 0)
    assert np.degrees(LiquidParams(fill_fraction=0.5).slopes()[0]) > 50.0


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
