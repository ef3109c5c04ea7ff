"""robot/qp/tasks.py: the objective's terms (end-effector task, Eq. 7; posture; torques) and their stacking."""

import dataclasses
import warnings

import mujoco
import numpy as np
import pytest

from carefulness.robot.dynamics import ArmDynamics
from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
from carefulness.robot.qp.tasks import Objective, TaskTarget, task_acceleration, torque_hessian
from carefulness.robot.scene import build_scene


@pytest.fixture(scope="module")
def dyn():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(with_cup=False)
    d = mujoco.MjData(scene.model)
    scene.reset(d)
    return ArmDynamics.from_scene(scene, d)


def _state(dyn, seed):
    rng = np.random.default_rng(seed)
    return 0.5 * rng.uniform(dyn.q_min, dyn.q_max), rng.uniform(-1.0, 1.0, 7)


@pytest.mark.parametrize("mode", [CAREFUL, NOT_CAREFUL], ids=lambda m: m.name)
@pytest.mark.parametrize("required", [False, True])
def test_objective_is_the_weighted_least_squares_of_the_tasks(dyn, mode, required):
    rng = np.random.default_rng(1)
    obj = Objective()
    q_post = rng.uniform(-0.5, 0.5, 7)
    obj.posture.set_posture(q_post)
    obj.set_params(mode)
    for seed in range(5):
        q, qd = _state(dyn, seed)
        terms = dyn.terms(q, qd)
        rot = terms.rot @ np.array([[1.0, 0.0, 0.0], [0.0, np.cos(0.2), -np.sin(0.2)], [0.0, np.sin(0.2), np.cos(0.2)]])
        target = TaskTarget(pos=terms.pos + rng.uniform(-0.1, 0.1, 3), vel=rng.uniform(-0.2, 0.2, 3),
                            acc=rng.uniform(-1, 1, 3), rot=rot, ang_vel=rng.uniform(-0.2, 0.2, 3),
                            orientation_required=required)
        obj.q[:], obj.qd[:] = q, qd
        dyn.compute(obj.q, obj.qd, vel_out=obj.ee.velocity_out)
        obj.ee.update(dyn, target)
        c = terms.h + dyn.damping * qd  # tau = M qdd + c
        obj.torque.update(dyn.M, c)
        H = obj.Ft @ obj.F
        g = obj.Lt @ obj.y
        # The same from the formulas: residual r = Jdot qd - xdd* (paper Eq. 7) with weights W.
        hold = mode.hold_orientation or required
        xdd = task_acceleration(mode, terms, target, hold)
        if hold:
            W = np.array([mode.w_pos] * 3 + [mode.w_rot] * 3)
        else:  # orientation free: the rotation rows only damp the angular velocity
            W = np.array([mode.w_pos] * 3 + [mode.w_rot_free] * 3)
            xdd[3:] = -mode.kd_rot_free * terms.vel[3:]
        r = terms.Jdqd - xdd
        w_post = mode.w_posture
        qdd_post = mode.kp_posture * (q_post - q) - mode.kd("posture") * qd
        # the torque term w_tau |tau|^2 with tau = M qdd + c (torque_hessian: its Hessian over tau)
        H_ref = 2 * terms.J.T @ np.diag(W) @ terms.J + 2 * w_post * np.eye(7) + terms.M @ torque_hessian(mode) @ terms.M
        g_ref = 2 * terms.J.T @ (W * r) - 2 * w_post * qdd_post + terms.M @ torque_hessian(mode) @ c
        np.testing.assert_allclose(H, H_ref, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(g, g_ref, rtol=1e-9, atol=1e-9)


def test_no_orientation_target_leaves_the_rotation_rows_to_damping(dyn):
    mode = dataclasses.replace(CAREFUL, w_rot_free=0.05, kd_rot_free=10.0)
    obj = Objective()
    obj.set_params(mode)
    q, qd = _state(dyn, 7)
    obj.q[:], obj.qd[:] = q, qd
    dyn.compute(obj.q, obj.qd, vel_out=obj.ee.velocity_out)
    obj.ee.update(dyn, TaskTarget(pos=dyn.pos + 0.01))  # rot None: no orientation task, even careful
    terms = dyn.terms(q, qd)
    r_rot = np.sqrt(2 * mode.w_rot_free) * (terms.Jdqd[3:] + mode.kd_rot_free * terms.vel[3:])
    np.testing.assert_allclose(obj.y[3:6], r_rot, atol=1e-12)


def test_torque_regularisation():
    np.testing.assert_allclose(torque_hessian(CAREFUL), 2 * CAREFUL.w_tau * np.eye(7))
