"""robot/trajectory.py: minimum-jerk references, the pick-and-place sequence (one run in physics), TaskParams."""

from pathlib import Path

import numpy as np
import pytest
import yaml

from _robot_sim import make_sim
from carefulness.robot.model import TIMESTEP
from carefulness.robot.qp.controller import QPController
from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
from carefulness.errors import ConfigError, RobotModelError
from carefulness.robot.scene import DEFAULT_CUP_POS, DEFAULT_PLACE_POS, GRASP_ROT, GRIPPER_CLOSED, READY_POS
from carefulness.robot.trajectory import TaskParams, min_jerk, pick_and_place, point_to_point


def test_min_jerk_boundary_conditions():
    p0, p1 = np.zeros(3), np.array([0.3, -0.1, 0.2])
    for t, want in ((0.0, p0), (2.0, p1), (5.0, p1)):
        p, v, a = min_jerk(p0, p1, 2.0, t)
        np.testing.assert_allclose(p, want)
        np.testing.assert_allclose(v, 0.0, atol=1e-12)
        np.testing.assert_allclose(a, 0.0, atol=1e-12)
    p, v, _ = min_jerk(p0, p1, 2.0, 1.0)
    np.testing.assert_allclose(p, (p0 + p1) / 2)
    np.testing.assert_allclose(v, 1.875 * (p1 - p0) / 2.0)


def test_careful_is_slower_and_params_are_arguments():
    a, b = np.zeros(3), np.array([0.3, 0.0, 0.0])
    assert point_to_point(a, b, GRASP_ROT, CAREFUL).duration > point_to_point(a, b, GRASP_ROT, NOT_CAREFUL).duration
    fast = TaskParams(mean_speed=1.0, min_duration=0.1)
    assert point_to_point(a, b, GRASP_ROT, CAREFUL, fast).duration < point_to_point(a, b, GRASP_ROT, CAREFUL).duration


CONFIG = Path(__file__).resolve().parents[1] / "workflow" / "config.yaml"


def robot_cfg() -> dict:
    return yaml.safe_load(CONFIG.read_text(encoding="utf-8"))["robot"]


def test_task_params_defaults_are_the_config_values():
    # One source of truth: the library defaults (tests, benches) are workflow/config.yaml's robot.task.
    assert TaskParams.from_config(robot_cfg()) == TaskParams()


def test_task_params_from_bad_config_name_the_key():
    cfg = robot_cfg()
    with pytest.raises(ConfigError, match="robot.task"):
        TaskParams.from_config({k: v for k, v in cfg.items() if k != "task"})
    for change, match in (({"lift": None}, "robot.task.lift must be a number"),
                          ({"grip_time": True}, "robot.task.grip_time must be a number"),
                          ({"speed": 1.0}, "unknown config keys under 'robot.task': speed"),
                          ({"mean_speed": 0.0}, "mean_speed must be a finite positive"),
                          ({"lift": -0.1}, "lift must be a finite non-negative")):
        with pytest.raises(ConfigError, match=match):
            TaskParams.from_config({**cfg, "task": {**cfg["task"], **change}})
    with pytest.raises(ConfigError, match="missing under 'robot.task': fine_speed"):
        TaskParams.from_config({**cfg, "task": {k: v for k, v in cfg["task"].items() if k != "fine_speed"}})
    with pytest.raises(RobotModelError):
        TaskParams(min_duration=float("nan"))


def test_default_pick_and_place_lasts_as_documented():
    # TaskParams' docstring: about 3.7 s not careful, 4.9 s careful, from the ready pose.
    cup, place = np.array(DEFAULT_CUP_POS), np.array(DEFAULT_PLACE_POS)
    assert pick_and_place(READY_POS, cup, place, GRASP_ROT, NOT_CAREFUL).duration == pytest.approx(3.7, abs=0.05)
    assert pick_and_place(READY_POS, cup, place, GRASP_ROT, CAREFUL).duration == pytest.approx(4.9, abs=0.05)


def test_pick_and_place_sequence():
    traj = pick_and_place(np.zeros(3), np.array(DEFAULT_CUP_POS), np.array(DEFAULT_PLACE_POS), GRASP_ROT, CAREFUL)
    names = [s.name for s in traj.moves]
    assert names == ["approach", "move_in", "close", "lift", "transfer", "reorient", "descend", "open", "retreat"]
    assert [s.gripper for s in traj.moves][2:7] == [GRIPPER_CLOSED] * 5
    for s0, s1 in zip(traj.moves, traj.moves[1:]):
        np.testing.assert_allclose(s0.end, s1.start)  # continuous
    target, grip, name = traj(traj.duration + 1.0)
    np.testing.assert_allclose(target.pos, traj.moves[-1].end)


@pytest.mark.parametrize("mode", [CAREFUL], ids=lambda m: m.name)
def test_careful_pick_and_place_moves_the_cup_upright(mode):
    sim = make_sim(with_cup=True)
    start, _ = sim.tool()
    traj = pick_and_place(start, np.array(DEFAULT_CUP_POS), np.array(DEFAULT_PLACE_POS), GRASP_ROT, mode)
    ctrl = QPController(sim.dyn, mode, q_posture=sim.q)
    log = sim.run(ctrl, lambda t: traj(t)[0], round((traj.duration + 0.3) / TIMESTEP), gripper_fn=lambda t: traj(t)[1])
    cup = sim.data.body("cup")
    assert log["fallback"] == 0
    assert np.linalg.norm(cup.xpos[:2] - np.array(DEFAULT_PLACE_POS)[:2]) < 0.04
    assert abs(cup.xpos[2] - DEFAULT_PLACE_POS[2]) < 0.01
    assert cup.xmat.reshape(3, 3)[2, 2] > np.cos(np.radians(5))  # upright on the shelf
    assert log["tilt"].max() < 5.0
