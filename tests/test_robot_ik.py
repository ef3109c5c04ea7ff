"""robot/ik.py: damped least-squares inverse kinematics of the arm."""

import warnings

import mujoco
import numpy as np
import pytest

from carefulness.errors import RobotModelError
from carefulness.robot.ik import solve_ik
from carefulness.robot.scene import GRASP_ROT, build_scene


@pytest.fixture(scope="module")
def model():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return build_scene(with_cup=False).model


def test_reaches_a_pose_in_the_workspace(model):
    target = np.array([0.7, 0.1, 0.55])
    q = solve_ik(model, "gripper/pinch", target, GRASP_ROT, np.array([0.0, 0.5, 0.0, -1.5, 0.0, 1.2, 0.0]))
    d = mujoco.MjData(model)
    d.qpos[[model.joint(f"joint{i}").qposadr[0] for i in range(1, 8)]] = q
    mujoco.mj_kinematics(model, d)
    site = d.site("gripper/pinch")
    np.testing.assert_allclose(site.xpos, target, atol=1e-5)
    np.testing.assert_allclose(site.xmat.reshape(3, 3), GRASP_ROT, atol=1e-5)
    rng = np.array([model.joint(f"joint{i}").range for i in range(1, 8)])
    assert np.all(q >= rng[:, 0]) and np.all(q <= rng[:, 1])


def test_unreachable_pose_raises_a_domain_error(model):
    with pytest.raises(RobotModelError, match="did not reach"):
        solve_ik(model, "gripper/pinch", np.array([3.0, 0.0, 0.5]), GRASP_ROT, np.zeros(7), iters=200)
