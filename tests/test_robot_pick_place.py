"""robot/pick_place.py: one simulated pick and place, both modes, with the liquid proxy."""

import dataclasses
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml

from carefulness.errors import RobotModelError
from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
from carefulness.robot.model import CONTROL_PERIOD, TIMESTEP
from carefulness.robot.pick_place import (
    RECORD_PERIOD, SETTLE_AFTER_S, FILL_LEVELS, clear_cache, demo_runs, period_steps, record_steps, simulate_pick_place,
    timing_from_config,
)
from carefulness.robot.scene import DEFAULT_CUP_POS, DEFAULT_PLACE_POS
from carefulness.robot.trajectory import TaskParams

MODES = {"careful": CAREFUL, "not_careful": NOT_CAREFUL}
TASK = TaskParams()


def run(mode, fill, cup=DEFAULT_CUP_POS, **kwargs):
    return simulate_pick_place(MODES[mode], FILL_LEVELS[fill], cup, DEFAULT_PLACE_POS, task_params=TASK, **kwargs)


@pytest.fixture(scope="module")
def demo():
    return demo_runs(MODES, TASK, record_every=50)


@pytest.fixture(scope="module", params=["careful", "not_careful"])
def full_run(request, demo):
    return demo[request.param]


def test_demo_runs_are_one_careful_and_one_careless_full_cup(demo):
    assert list(demo) == ["careful", "not_careful"]
    for name, r in demo.items():
        assert r.mode == name and r.fill_fraction == FILL_LEVELS["full"] and r.n_spheres > 0
        tr = r.track
        assert tr is not None and tr.liquid is not None and tr.liquid.shape[1] == r.n_spheres
        n = tr.t.shape[0]
        assert tr.body_pos.shape == (n, len(tr.body_names), 3) and tr.joint_torque.shape == (n, 7)
        assert len(tr.move) == n and tr.move[0] == "approach" and tr.move[-1] == "retreat"
        assert tr.liquid_radius == pytest.approx(0.005)
    with pytest.raises(RobotModelError, match="not_careful"):
        demo_runs({"careful": CAREFUL}, TASK)


def test_pick_and_place_delivers_the_cup_upright_in_both_modes(full_run):
    r = full_run
    assert r.cup_error_m < 0.03, r.summary()
    assert r.cup_final_tilt_deg < 10.0
    assert r.n_fallbacks == 0 and r.torque_violations == 0
    assert np.linalg.norm(r.cup_final_pos[:2] - np.array(DEFAULT_PLACE_POS)[:2]) < 0.03


def test_completion_is_measured_the_cup_released_and_at_rest(full_run):
    r = full_run
    # measured in the simulation: after the gripper starts opening, before the simulation ends
    assert r.cup_settled and r.release_time_s < r.completion_time_s <= r.n_steps * TIMESTEP
    # the plan's duration is its own field: the open move and the retreat after the release
    assert r.planned_duration_s > r.release_time_s + TASK.grip_time
    assert r.completion_time_s != r.planned_duration_s
    tr = r.track
    after = tr.t >= r.completion_time_s
    # from then on the cup stands still (its centre moves less than a millimetre)
    assert np.abs(tr.cup_pos[after] - tr.cup_pos[after][-1]).max() < 1e-3
    assert r.summary()["planned_duration_s"] == r.planned_duration_s


@pytest.mark.parametrize(("mode", "fill"), [("careful", "full"), ("not_careful", "full"), ("not_careful", "empty")])
def test_a_run_ends_once_the_task_is_over_and_the_cup_at_rest_with_the_same_outcome(mode, fill):
    short = run(mode, fill, record_every=10)
    whole = run(mode, fill, record_every=10, stop_when_settled=False)
    task_end = round(short.planned_duration_s / TIMESTEP)
    assert whole.n_steps == task_end + round(SETTLE_AFTER_S / TIMESTEP)
    assert task_end <= short.n_steps < whole.n_steps  # the released cup rested by the task's end here
    a, b = short.summary(), whole.summary()
    for k in ("completion_time_s", "spilled_fraction", "n_spilled", "placed", "cup_settled", "peak_cup_tilt_deg",
              "peak_gripper_tilt_deg", "peak_cup_acc_m_s2", "torque_violations", "env_contact_steps"):
        assert a[k] == b[k], k
    assert a["cup_error_m"] == pytest.approx(b["cup_error_m"], abs=1e-5)
    assert a["cup_final_tilt_deg"] == pytest.approx(b["cup_final_tilt_deg"], abs=0.01)  # the cup creeps, a little
    # the track is the whole run's, cut where the short run ended
    n = short.track.t.shape[0]
    assert short.track.t[-1] <= short.n_steps * TIMESTEP < short.track.t[-1] + 10 * TIMESTEP
    np.testing.assert_array_equal(short.track.body_pos, whole.track.body_pos[:n])


def test_careful_full_cup_spills_nothing_not_careful_spills(full_run):
    r = full_run
    if r.mode == "careful":
        assert r.n_spilled == 0 and r.peak_gripper_tilt_deg < 8.0
    else:
        # The careless transport tilts the full cup past water's spill angle: a clear share spills.
        assert r.spilled_fraction >= 0.15 and r.peak_gripper_tilt_deg > 20.0, r.summary()


def test_empty_cup_never_spills_and_run_is_deterministic():
    a = run("not_careful", "empty", record_every=100)
    assert a.n_spheres == 0 and a.spilled_fraction == 0.0 and a.placed and a.track.liquid is None
    b = run("not_careful", "empty", record_every=100)
    assert a.cup_final_pos.tolist() == b.cup_final_pos.tolist()
    assert np.array_equal(a.track.joint_torque, b.track.joint_torque)


def test_half_full_cup_does_not_spill_in_either_mode():
    for mode in ("careful", "not_careful"):
        r = run(mode, "half", with_track=False)
        assert r.placed and r.n_spilled == 0, r.summary()


@pytest.mark.parametrize("dx", [-0.05, 0.0, 0.05])
@pytest.mark.parametrize("dy", [-0.05, 0.0, 0.05])
def test_careful_full_cup_spills_nothing_across_the_pick_region(dx, dy):
    cup = (DEFAULT_CUP_POS[0] + dx, DEFAULT_CUP_POS[1] + dy, DEFAULT_CUP_POS[2])
    r = run("careful", "full", cup, with_track=False)
    assert r.placed and r.n_spilled == 0, r.summary()
    assert r.env_contact_steps == 0, r.summary()  # the wrist stays off the table


@pytest.mark.parametrize("dx", [-0.05, 0.0, 0.05])
@pytest.mark.parametrize("dy", [-0.05, 0.0, 0.05])
def test_careless_empty_cup_is_placed_without_touching_the_furniture_across_the_pick_region(dx, dy):
    # The light empty cup with the free orientation of the careless mode: the gripper must come upright
    # before it opens, or its fingers drag the cup over as it withdraws.
    cup = (DEFAULT_CUP_POS[0] + dx, DEFAULT_CUP_POS[1] + dy, DEFAULT_CUP_POS[2])
    r = run("not_careful", "empty", cup, with_track=False)
    assert r.placed and r.cup_settled and r.cup_final_tilt_deg < 5.0, r.summary()
    assert r.env_contact_steps == 0, r.summary()


def test_a_wrist_level_with_a_low_grasp_presses_on_the_table_and_is_counted():
    # The collision cover's flange sphere (6 cm) reaches below a grasp 5.5 cm above the table's top.
    low = dataclasses.replace(TASK, grasp_height=0.055)
    cup = (DEFAULT_CUP_POS[0] + 0.05, DEFAULT_CUP_POS[1], DEFAULT_CUP_POS[2])
    r = simulate_pick_place(CAREFUL, 0.0, cup, DEFAULT_PLACE_POS, task_params=low, with_track=False)
    assert r.env_contact_steps >= 10, r.summary()
    assert r.summary()["env_contact_steps"] == r.env_contact_steps


def test_a_run_does_not_depend_on_earlier_runs():
    clear_cache()
    a = run("careful", "full", (0.78, -0.12, 0.4), with_track=False)
    run("not_careful", "full", with_track=False)
    run("careful", "empty", (0.82, -0.18, 0.4), with_track=False)
    b = run("careful", "full", (0.78, -0.12, 0.4), with_track=False)
    assert a.cup_final_pos.tolist() == b.cup_final_pos.tolist()
    assert (a.peak_cup_tilt_deg, a.n_spilled, a.peak_cup_acc_m_s2) == (b.peak_cup_tilt_deg, b.n_spilled, b.peak_cup_acc_m_s2)
    assert a.controller_time_s > 0 and a.physics_time_s > 0
    assert a.controller_time_s + a.physics_time_s <= a.wall_time_s


def test_bad_arguments_raise_a_domain_error():
    for kwargs, match in (({"mode": "careful"}, "ModeParams"), ({"fill_fraction": "full"}, "fill_fraction"),
                          ({"fill_fraction": 1.5}, "fill_fraction"), ({"cup_pos": (0.8, 0.0)}, "3-vectors"),
                          ({"task_params": None}, "TaskParams"), ({"record_every": 0}, "record_every")):
        args = {"mode": CAREFUL, "fill_fraction": 0.9, "cup_pos": DEFAULT_CUP_POS, "place_pos": DEFAULT_PLACE_POS,
                "task_params": TASK, **kwargs}
        with pytest.raises(RobotModelError, match=match):
            simulate_pick_place(args.pop("mode"), args.pop("fill_fraction"), args.pop("cup_pos"),
                                args.pop("place_pos"), **args)


def test_the_robot_package_never_imports_the_recordings():
    # robot/ hands plain data to carefulness.record; importing it must not load the recording module (or rerun).
    code = ("import sys, carefulness.robot.pick_place, carefulness.robot.calibration; "
            "assert 'carefulness.record' not in sys.modules and 'rerun' not in sys.modules, sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_the_gripper_cup_contact_test_sees_only_contacts_between_the_two():
    import mujoco

    from carefulness.robot.pick_place import _cell, _place, _sides, _touches

    cell = _cell(None, TIMESTEP)
    m = cell.scene.model
    d = _place(cell, np.asarray(DEFAULT_CUP_POS, float), np.asarray(DEFAULT_PLACE_POS, float))
    side = cell.grip_cup
    assert set(np.unique(side)) == {0, 1, 2} and np.all((side == 2) == (m.geom_bodyid == cell.cup_id))
    for _ in range(20):  # the cup comes to stand on the table (the robot at its ready pose, unactuated)
        mujoco.mj_step(m, d)
    # contacts with the table, none with the gripper
    assert d.ncon > 0 and not _touches(d, side)
    # the cup's base moved onto a colliding geom of the gripper: contacts between the two
    finger = next(g for g in np.flatnonzero(side == 1) if m.geom_contype[g] or m.geom_conaffinity[g])
    d.qpos[cell.cup_qadr:cell.cup_qadr + 3] = d.geom_xpos[finger]
    mujoco.mj_forward(m, d)
    assert _touches(d, side)
    # the same contacts with the two sides swapped, and a geom on both sides is refused
    assert _touches(d, np.where(side == 0, 0, 3 - side).astype(np.int8))
    with pytest.raises(RobotModelError, match="both sides"):
        _sides(side == 1, side >= 1)


def test_the_recording_and_control_periods_are_whole_numbers_of_physics_steps():
    assert record_steps(0.02, 0.002) == 10 and record_steps(0.02, 0.001) == 20
    assert period_steps(0.004, 0.002, what="control") == 2
    # the workflow's config gives the library's defaults (the benches and the tests run with them)
    cfg = yaml.safe_load((Path(__file__).resolve().parents[1] / "workflow" / "config.yaml").read_text())["robot"]
    assert timing_from_config(cfg) == {"timestep": TIMESTEP, "control_period": CONTROL_PERIOD, "record_every": 8}
    assert record_steps(RECORD_PERIOD, TIMESTEP) == 8 and period_steps(CONTROL_PERIOD, TIMESTEP) == 2
    with pytest.raises(RobotModelError, match="timestep"):
        timing_from_config({**cfg, "timestep": "2 ms"})
    with pytest.raises(RobotModelError, match="robot.control_period"):
        timing_from_config({**cfg, "control_period": 0.003})
    for bad in (0.005, 0.0, -0.02):
        with pytest.raises(RobotModelError, match="whole number of physics steps"):
            record_steps(bad, 0.002)
    with pytest.raises(RobotModelError, match="timestep"):
        run("careful", "empty", timestep=0.0)
    with pytest.raises(RobotModelError, match="control period"):
        run("careful", "empty", control_period=0.001)  # shorter than the 2.5 ms physics step
    with pytest.raises(RobotModelError, match="control period must be a number"):
        run("careful", "empty", control_period="4 ms")


def test_the_torques_are_held_between_control_steps():
    # One QP every control period, the same torque for the physics steps between; the statistics count QPs.
    r = run("careful", "empty", record_every=1, with_track=True)
    assert r.n_control_steps == -(-r.n_steps // 2)
    tau = r.track.joint_torque[: 2 * (len(r.track.joint_torque) // 2)]
    assert np.array_equal(tau[0::2], tau[1::2]), "the torque changed between control steps"
    assert np.all(np.any(tau[2::2] != tau[:-2:2], axis=1)), "a control step left the torque unchanged"
    every = run("careful", "empty", record_every=1, control_period=TIMESTEP)
    assert every.n_control_steps == every.n_steps


@pytest.mark.parametrize(("mode", "fill"), [("not_careful", "full"), ("careful", "full")])
def test_the_outcome_is_that_of_1_ms_steps_and_a_qp_every_step(mode, fill):
    # The default 2.5 ms step and 5 ms control period against 1 ms and a QP every step (2.5 times the physics
    # steps, 5 times the QPs; the recording period the same 20 ms): the same spill, tilts and place, within the
    # tolerances carefulness.bench.outcomes holds the robot stage to.
    from carefulness.bench.outcomes import TOLERANCES

    a = run(mode, fill, cup=(0.77, -0.12, DEFAULT_CUP_POS[2]), with_track=False)
    b = run(mode, fill, cup=(0.77, -0.12, DEFAULT_CUP_POS[2]), record_every=20, with_track=False, timestep=0.001,
            control_period=0.001)
    assert b.n_steps > 2.4 * a.n_steps and b.n_control_steps > 4.9 * a.n_control_steps
    assert a.n_spilled == b.n_spilled and a.placed and b.placed
    assert a.planned_duration_s == b.planned_duration_s
    assert a.torque_violations == b.torque_violations == 0 and a.env_contact_steps == b.env_contact_steps == 0
    for k in ("peak_cup_tilt_deg", "peak_gripper_tilt_deg", "cup_final_tilt_deg", "cup_error_m"):
        assert abs(getattr(a, k) - getattr(b, k)) <= TOLERANCES[k], k
    if mode == "not_careful":
        assert a.n_spilled > 0  # the comparison has teeth: the careless full cup spills at both steps
