"""How the liquid proxy compares with water: the tilt at which it first spills, measured.

:func:`static_spill_tilt` tilts the cup, with the proxy of
:mod:`carefulness.robot.liquid` settled in it, slowly in the workcell of
:mod:`carefulness.robot.scene` and reports the first tilt [deg] at which a
sphere leaves the cup: water in the same cup spills at
``atan(freeboard / inner radius)`` (about 15 deg at 90 % fill). A check of the
cones' calibration, run by the tests; the workflow does not call it. World
frame of the scene, SI units, angles in degrees.

It lives here, not in :mod:`carefulness.robot.liquid`, because it needs the
scene, and the scene pours the liquid (the scene imports the liquid, never
the other way round).
"""

from __future__ import annotations

import math
import warnings

import mujoco
import numpy as np

from carefulness.robot.cup import CUP, CUP_BODY, CupGeometry
from carefulness.robot.liquid import LiquidParams, liquid_body_ids, spilled_mask
from carefulness.robot.scene import build_scene

__all__ = ["static_spill_tilt"]


def static_spill_tilt(
    params: LiquidParams | None = None,
    *,
    step_deg: float = 1.0,
    hold_s: float = 0.25,
    max_deg: float = 60.0,
    cup: CupGeometry = CUP,
) -> float:
    """Measured tilt [deg] at which the proxy first loses a sphere when the cup is tilted slowly.

    The cup (with the liquid settled in it; the arm, without its gripper, is
    held still and touches nothing) is lifted clear of the
    table and tilted kinematically about a horizontal axis through its base
    centre, ``step_deg`` at a time (each increment over 20 ms), holding
    ``hold_s`` at every angle. Returns the first angle at which a sphere is
    spilled (:func:`spilled_mask`), ``inf`` if none by ``max_deg``.
    """
    p = params or LiquidParams()
    if p.count(cup) == 0:
        return math.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(with_gripper=False, liquid=p, cup=cup)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    cid = m.body(CUP_BODY).id
    jnt = m.body_jntadr[cid]
    qa, va = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
    ids = liquid_body_ids(m)
    sphere_v = {m.jnt_dofadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] in set(ids.tolist())}
    other_v = np.array([v for v in range(m.nv) if v not in sphere_v and not va <= v < va + 6], int)
    arm_q = d.qpos.copy()
    lift = np.array([0.0, 0.0, 0.05])
    # Raise the cup and its liquid together (the sphere slide joints carry world offsets).
    for j in range(m.njnt):
        if m.jnt_bodyid[j] in set(ids.tolist()) and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            d.qpos[m.jnt_qposadr[j]] += float(m.jnt_axis[j] @ lift)
    d.qpos[qa : qa + 3] += lift
    pivot = d.qpos[qa : qa + 3].copy()
    dt = m.opt.timestep
    ramp = max(1, int(round(0.02 / dt)))
    hold = max(1, int(round(hold_s / dt)))
    quat = np.zeros(4)
    angle = 0.0
    while angle < max_deg + 1e-9:
        for k in range(ramp + hold):
            a = angle + step_deg * min(1.0, (k + 1) / ramp)
            rate = math.radians(step_deg) / (ramp * dt) if k < ramp else 0.0
            mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 1.0, 0.0]), math.radians(a))
            d.qpos[qa : qa + 3] = pivot
            d.qpos[qa + 3 : qa + 7] = quat
            d.qvel[va : va + 6] = 0.0
            d.qvel[va + 3 + 1] = rate  # free joint: angular velocity in the body frame, about local y
            d.qpos[other_v] = arm_q[other_v]  # the arm's dofs come first; hold them still
            d.qvel[other_v] = 0.0
            mujoco.mj_step(m, d)
            if spilled_mask(m, d, p, cup, ids=ids).any():
                return a
        angle += step_deg
    return math.inf
