"""Speed of the robot controller and of the simulation: ``run(n_steps, seed) -> dict``.

Times in microseconds; the baselines (one ``mj_step`` and one Pinocchio
``rnea`` of the same model, measured in the same process) let the figures be
read as ratios on any machine.
"""

from __future__ import annotations

import time
import warnings
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

__all__ = ["run"]


def _stats(x: list[float]) -> dict[str, float]:
    a = np.asarray(x)
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99))}


def run(n_steps: int = 5000, seed: int = 0) -> dict[str, Any]:
    """Closed-loop run with the gripper attached: random reachable targets, careful mode (library default).

    Returns medians and p99s of one control step (Pinocchio terms + QP) split
    into its parts, the real-time factors of ``mj_step`` alone and of
    step + controller at the 1 ms step (gripper attached, empty cup), the same
    with the liquid proxy in the cup, and the baselines with ratios.
    """
    from carefulness.robot.qp.controller import QPController, TaskTarget
    from carefulness.robot.modes import CAREFUL
    from carefulness.robot.dynamics import ArmDynamics
    from carefulness.robot.scene import build_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene()
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    dyn = ArmDynamics.from_scene(scene)
    qa, va, act = scene.arm_qpos_adr, scene.arm_dof_adr, scene.arm_actuators
    ctrl = QPController(dyn, CAREFUL, q_posture=d.qpos[qa].copy())
    rng = np.random.default_rng(seed)
    p0 = d.site(scene.tool_site).xpos.copy()
    R0 = d.site(scene.tool_site).xmat.reshape(3, 3).copy()
    targets = [p0 + rng.uniform(-0.08, 0.08, 3) for _ in range(max(1, n_steps // 500 + 1))]
    terms, qp, total, step_ctrl, cpu = [], [], [], [], []
    fallbacks = 0
    t_loop = time.perf_counter()
    for k in range(n_steps):
        t0 = time.perf_counter()
        c0 = time.thread_time_ns()
        out = ctrl.step(d.qpos[qa], d.qvel[va], TaskTarget(pos=targets[k // 500], rot=R0))
        c1 = time.thread_time_ns()
        t1 = time.perf_counter()
        cpu.append((c1 - c0) / 1e3)
        d.ctrl[act] = out.tau
        mujoco.mj_step(m, d)
        t2 = time.perf_counter()
        terms.append(out.terms_time_us)
        qp.append(out.solve_time_us)
        total.append((t1 - t0) * 1e6)
        step_ctrl.append((t2 - t0) * 1e6)
        fallbacks += out.fallback
    loop_s = time.perf_counter() - t_loop
    # mj_step alone (zero torque would let the arm fall: hold the last torques)
    mj = []
    for _ in range(min(n_steps, 2000)):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d)
        mj.append((time.perf_counter() - t0) * 1e6)
    q, v = d.qpos[qa].copy(), d.qvel[va].copy()
    rnea = []
    for _ in range(2000):
        t0 = time.perf_counter()
        pin.rnea(dyn.model, dyn.data, q, v, np.zeros(7))
        rnea.append((time.perf_counter() - t0) * 1e6)
    # The same with the liquid proxy in the cup (full cup, cup at rest on the table).
    from carefulness.robot.liquid import LiquidParams

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene_l = build_scene(liquid=LiquidParams())
    ml = scene_l.model
    dl = mujoco.MjData(ml)
    scene_l.reset(dl)
    ctrl_l = QPController(dyn, CAREFUL, q_posture=dl.qpos[qa].copy())
    mj_l, loop_l = [], []
    target_l = TaskTarget(pos=p0, rot=R0)
    for _ in range(min(n_steps, 2000)):
        t0 = time.perf_counter()
        out = ctrl_l.step(dl.qpos[qa], dl.qvel[va], target_l)
        dl.ctrl[act] = out.tau
        t1 = time.perf_counter()
        mujoco.mj_step(ml, dl)
        t2 = time.perf_counter()
        mj_l.append((t2 - t1) * 1e6)
        loop_l.append((t2 - t0) * 1e6)
    dt_us = m.opt.timestep * 1e6
    mj_med, rnea_med = float(np.median(mj)), float(np.median(rnea))
    ctrl_med = float(np.median(total))
    return {
        "n_steps": n_steps,
        "seed": seed,
        "control_step": _stats(total),
        # CPU time of the thread: insensitive to the process being pre-empted.
        "control_step_cpu": _stats(cpu),
        "pinocchio_terms": _stats(terms),
        "qp": _stats(qp),
        "qp_fallbacks": int(fallbacks),
        "mj_step": _stats(mj),
        "step_plus_controller": _stats(step_ctrl),
        "real_time_factor_mj_step": dt_us / mj_med,
        "real_time_factor_step_plus_controller": dt_us / float(np.median(step_ctrl)),
        "real_time_factor_loop_wall": n_steps * m.opt.timestep / loop_s,
        "mj_step_with_liquid": _stats(mj_l),
        "n_liquid_spheres": int(LiquidParams().count()),
        "real_time_factor_mj_step_with_liquid": dt_us / float(np.median(mj_l)),
        "real_time_factor_step_plus_controller_with_liquid": dt_us / float(np.median(loop_l)),
        "baseline_rnea_us": rnea_med,
        "control_step_over_mj_step": ctrl_med / mj_med,
        "control_step_over_rnea": ctrl_med / rnea_med,
    }
