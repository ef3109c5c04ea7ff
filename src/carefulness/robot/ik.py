"""Inverse kinematics of the arm: the joint angles that put a site at a pose.

Used to build the scene's "ready" keyframe. World frame, SI units (m, rad);
an orientation is a (3, 3) rotation matrix of the site frame in the world.
"""

from __future__ import annotations

import mujoco
import numpy as np

from carefulness.errors import RobotModelError
from carefulness.robot.model import ARM_JOINTS

__all__ = ["solve_ik"]


def solve_ik(
    model: mujoco.MjModel,
    site: str,
    pos: np.ndarray,
    rot: np.ndarray,
    q0: np.ndarray,
    *,
    iters: int = 1000,
    tol: float = 1e-6,
) -> np.ndarray:
    """Arm configuration (7,) [rad] putting ``site`` at ``pos`` [m] with orientation ``rot`` (world).

    Damped least squares on MuJoCo's site Jacobian from ``q0`` [rad], each
    step at most 0.2 rad long and clamped to 0.05 rad inside the joint
    ranges; converged when the pose error (position [m] and rotation vector
    [rad] stacked) is below ``tol``. Raises :class:`RobotModelError` when the
    pose is not reached in ``iters`` steps (an unreachable target).
    """
    data = mujoco.MjData(model)
    qa = np.array([model.joint(j).qposadr[0] for j in ARM_JOINTS])
    dof = np.array([model.joint(j).dofadr[0] for j in ARM_JOINTS])
    rng = np.array([model.joint(j).range for j in ARM_JOINTS])
    q = np.asarray(q0, float).copy()
    sid = model.site(site).id
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    err = np.inf
    for _ in range(iters):
        data.qpos[qa] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        R = data.site_xmat[sid].reshape(3, 3)
        e_rot = np.zeros(3)
        mujoco.mju_mat2Quat(qcur := np.zeros(4), R.ravel())
        mujoco.mju_mat2Quat(qdes := np.zeros(4), np.asarray(rot, float).ravel())
        mujoco.mju_subQuat(e_rot, qdes, qcur)  # body-frame error
        e = np.concatenate([pos - data.site_xpos[sid], R @ e_rot])
        err = float(np.linalg.norm(e))
        if err < tol:
            return q
        mujoco.mj_jacSite(model, data, jacp, jacr, sid)
        J = np.vstack([jacp[:, dof], jacr[:, dof]])
        JJt = J @ J.T + 1e-3 * np.eye(6)
        dq = J.T @ np.linalg.solve(JJt, e)
        n = np.linalg.norm(dq)
        dq *= min(1.0, 0.2 / max(n, 1e-12))
        q = np.clip(q + dq, rng[:, 0] + 0.05, rng[:, 1] - 0.05)
    raise RobotModelError(
        f"inverse kinematics did not reach pos={np.round(pos, 3).tolist()} (residual {err:.2e});"
        " choose a target inside the arm's workspace"
    )
