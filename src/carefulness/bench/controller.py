"""Speed of the robot controller and of the simulation: ``run(...) -> dict``.

The headline is the control step (Pinocchio terms + the 7-variable QP) in the
closed loop the workflow runs: the pick and place of :mod:`carefulness.robot.pick_place`,
careful and not careful, with a full and an empty cup. Its baseline is the
``mj_step`` of the same scene in the same loop (each control step and the
physics step it drives are timed one after the other), so the ratio
``control_step_over_mj_step`` reads the same on any machine and under load.
Also: the same runs with every step handed to ProxSuite (the controller's
``box_first=False``: what the box-QP shortcut buys), a stress
run with random step targets that drive joints onto their limits (the old
bench), the cost of the liquid proxy (``mj_step`` with and without it, in the
same task), one Pinocchio ``rnea`` as a second baseline, and the same step
repeated at one fixed state (constant work: what is left of its tail is the
machine's, the floor under the task's p99). Times in
microseconds: medians and p99 over steps; repeated ``repeats`` times, the
median of the repeats reported with their spread.
"""

from __future__ import annotations

import os
import time
import warnings
from typing import Any

import mujoco
import numpy as np
import pinocchio as pin

from carefulness.bench.machine import machine_facts

__all__ = ["run"]


def _stats(x: Any) -> dict[str, float]:
    a = np.asarray(x, float)
    return {"median_us": float(np.median(a)), "p99_us": float(np.percentile(a, 99))}


def _task_runs(box_first: bool) -> dict[str, Any]:
    """The four pick and places (mode x fill) of the default task; per-step times pooled over them."""
    from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
    from carefulness.robot.pick_place import FILL_LEVELS, simulate_pick_place
    from carefulness.robot.scene import DEFAULT_CUP_POS, DEFAULT_PLACE_POS
    from carefulness.robot.trajectory import TaskParams

    out: dict[str, Any] = {"runs": []}
    for mode in (CAREFUL, NOT_CAREFUL):
        for fill in ("full", "empty"):
            r = simulate_pick_place(mode, FILL_LEVELS[fill], DEFAULT_CUP_POS, DEFAULT_PLACE_POS, task_params=TaskParams(),
                                    with_track=False, box_first=box_first)
            out["runs"].append({
                "mode": mode.name, "fill": fill, "n_steps": r.n_steps, "n_control_steps": r.n_control_steps,
                "control_step": {"median_us": r.control_median_us, "p99_us": r.control_p99_us},
                "mj_step": {"median_us": r.physics_median_us, "p99_us": r.physics_p99_us},
                "qp_proxsuite_share": r.qp_proxsuite_steps / r.n_control_steps,
                "spilled_fraction": r.spilled_fraction, "peak_cup_tilt_deg": r.peak_cup_tilt_deg,
                "torque_violations": r.torque_violations, "n_fallbacks": r.n_fallbacks,
            })
    return out


def _ready_controller() -> tuple[Any, mujoco.MjModel, mujoco.MjData, Any, Any]:
    """(scene, model, data, dynamics, controller): the default workcell (empty cup on the table) reset
    to its ready pose, and a careful-mode controller holding that posture."""
    from carefulness.robot.dynamics import ArmDynamics
    from carefulness.robot.modes import CAREFUL
    from carefulness.robot.qp.controller import QPController
    from carefulness.robot.scene import build_scene

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene()
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    dyn = ArmDynamics.from_scene(scene)
    ctrl = QPController(dyn, CAREFUL, q_posture=d.qpos[scene.arm_qpos_adr].copy())
    return scene, m, d, dyn, ctrl


def _closed_loop_random(n_steps: int, seed: int) -> dict[str, Any]:
    """The stress run: random 8 cm step targets every 0.5 s around the ready pose (careful mode, empty
    cup on the table); joints end up on their position and speed limits, so most steps need ProxSuite."""
    from carefulness.robot.qp.controller import BOX_QP, UNCONSTRAINED, TaskTarget

    scene, m, d, dyn, ctrl = _ready_controller()
    qa, va, act = scene.arm_qpos_adr, scene.arm_dof_adr, scene.arm_actuators
    rng = np.random.default_rng(seed)
    p0 = d.site(scene.tool_site).xpos.copy()
    R0 = d.site(scene.tool_site).xmat.reshape(3, 3).copy()
    targets = [TaskTarget(pos=p0 + rng.uniform(-0.08, 0.08, 3), rot=R0) for _ in range(n_steps // 500 + 1)]
    total, terms, qp, mj, cpu, unc, prox = (np.zeros(n_steps) for _ in range(7))
    perf, thread = time.perf_counter, time.thread_time_ns
    for k in range(n_steps):
        c0 = thread()
        t0 = perf()
        out = ctrl.step(d.qpos[qa], d.qvel[va], targets[k // 500])
        t1 = perf()
        c1 = thread()
        d.ctrl[act] = out.tau
        mujoco.mj_step(m, d)
        t2 = perf()
        total[k], mj[k], cpu[k] = (t1 - t0) * 1e6, (t2 - t1) * 1e6, (c1 - c0) / 1e3
        terms[k], qp[k], unc[k] = out.terms_time_us, out.solve_time_us, out.status == UNCONSTRAINED
        prox[k] = out.status not in (UNCONSTRAINED, BOX_QP)
    q, v = d.qpos[qa].copy(), d.qvel[va].copy()
    rnea = np.zeros(2000)
    zero = np.zeros(7)
    for i in range(rnea.size):
        t0 = perf()
        pin.rnea(dyn.model, dyn.data, q, v, zero)
        rnea[i] = (perf() - t0) * 1e6
    return {
        "n_steps": n_steps, "seed": seed, "control_step": _stats(total), "control_step_cpu": _stats(cpu),
        "pinocchio_terms": _stats(terms), "qp": _stats(qp), "mj_step": _stats(mj),
        "unconstrained_share": float(unc.mean()), "proxsuite_share": float(prox.mean()), "qp_fallbacks": int(ctrl.n_fallbacks),
        "control_step_over_mj_step": float(np.median(total) / np.median(mj)),
        "baseline_rnea_us": float(np.median(rnea)),
        "control_step_over_rnea": float(np.median(total) / np.median(rnea)),
    }


def _fixed_state(n_steps: int) -> dict[str, Any]:
    """The same control step at one fixed state, ``n_steps`` times: the tail of constant work here.

    Careful mode, the arm at the ready pose, a target 2 cm off: every call
    does the same arithmetic (the box QP's warm start is its own answer from
    the call before). Between calls, one ``mj_step`` of the scene runs untimed
    on a copy of the state, as in the loop, so the caches see what they see
    there. Whatever spread these times have is the machine's (and the
    interpreter's), not the controller's: the floor under the task's p99.
    """
    from carefulness.robot.qp.controller import TaskTarget

    scene, m, d, _, ctrl = _ready_controller()
    d2 = mujoco.MjData(m)
    qa, va = scene.arm_qpos_adr, scene.arm_dof_adr
    site = d.site(scene.tool_site)
    target = TaskTarget(pos=site.xpos + np.array([0.02, 0.0, 0.0]), rot=site.xmat.reshape(3, 3).copy())
    q, qd = d.qpos[qa].copy(), d.qvel[va].copy()
    total = np.zeros(n_steps)
    perf = time.perf_counter
    taus = []
    for k in range(n_steps):
        t0 = perf()
        out = ctrl.step(q, qd, target)
        total[k] = (perf() - t0) * 1e6
        if k in (1, n_steps - 1):  # after the first call, every answer is the same: constant work
            taus.append(out.tau)
        mujoco.mj_copyData(d2, m, d)
        mujoco.mj_step(m, d2)
    st = _stats(total)
    return {"n_steps": n_steps, "control_step": st, "p99_over_median": st["p99_us"] / st["median_us"],
            "same_answer_every_call": bool(np.array_equal(taus[0], taus[-1])), "status": out.status}


def _pool(runs: list[dict[str, Any]], key: str, stat: str, fills: tuple[str, ...] = ("full", "empty")) -> float:
    """The median over runs of one per-run statistic (runs are weighted alike)."""
    return float(np.median([r[key][stat] for r in runs if r["fill"] in fills]))


def run(n_steps: int = 5000, seed: int = 0, repeats: int = 3) -> dict[str, Any]:
    """The controller bench (see the module docstring); ``repeats`` rounds, each: the task runs with the
    shortcut, the same without it, and the stress run of ``n_steps`` steps."""
    load0 = os.getloadavg()
    rounds = []
    for i in range(repeats):
        fast = _task_runs(True)["runs"]
        proxsuite = _task_runs(False)["runs"]
        stress = _closed_loop_random(n_steps, seed + i)
        rounds.append({"task": fast, "task_proxsuite_every_step": proxsuite, "stress_random_targets": stress,
                       "fixed_state": _fixed_state(n_steps)})
    load1 = os.getloadavg()

    def summary(runs_key: str) -> dict[str, Any]:
        per = []
        for r in rounds:
            runs = r[runs_key]
            ctrl_med = _pool(runs, "control_step", "median_us")
            mj_med = _pool(runs, "mj_step", "median_us", ("empty",))  # the arm, the gripper and the cup, no liquid
            ctrl_p99 = _pool(runs, "control_step", "p99_us")
            mj_p99 = _pool(runs, "mj_step", "p99_us", ("empty",))
            per.append({
                "control_step_median_us": ctrl_med,
                "control_step_p99_us": ctrl_p99,
                "mj_step_median_us": mj_med,
                "control_step_over_mj_step": ctrl_med / mj_med,
                # the tail against the tail of the same loop's mj_step (this machine's jitter hits both)
                "mj_step_p99_us": mj_p99,
                "control_step_p99_over_mj_step_p99": ctrl_p99 / mj_p99,
                "proxsuite_share": float(np.mean([x["qp_proxsuite_share"] for x in runs])),
            })
        return {k: float(np.median([p[k] for p in per])) for k in per[0]} | {
            "spread_over_repeats": {k: [round(p[k], 3) for p in per] for k in per[0]}}

    liquid = []
    for r in rounds:
        full = _pool(r["task"], "mj_step", "median_us", ("full",))
        empty = _pool(r["task"], "mj_step", "median_us", ("empty",))
        liquid.append(full / empty)
    stress = [r["stress_random_targets"] for r in rounds]
    return {
        "what": "one control step (Pinocchio terms + the 7-variable QP) in the closed-loop pick and place, "
                "against the mj_step of the same scene timed in the same loop",
        "control_step": summary("task"),
        "control_step_proxsuite_every_step": summary("task_proxsuite_every_step"),
        "stress_random_targets": {
            "control_step_median_us": float(np.median([s["control_step"]["median_us"] for s in stress])),
            "control_step_p99_us": float(np.median([s["control_step"]["p99_us"] for s in stress])),
            "control_step_over_mj_step": float(np.median([s["control_step_over_mj_step"] for s in stress])),
            "unconstrained_share": float(np.median([s["unconstrained_share"] for s in stress])),
            "proxsuite_share": float(np.median([s["proxsuite_share"] for s in stress])),
            "pinocchio_terms_median_us": float(np.median([s["pinocchio_terms"]["median_us"] for s in stress])),
            "qp_median_us": float(np.median([s["qp"]["median_us"] for s in stress])),
            "baseline_rnea_us": float(np.median([s["baseline_rnea_us"] for s in stress])),
            "control_step_over_rnea": float(np.median([s["control_step_over_rnea"] for s in stress])),
        },
        "fixed_state": {
            "what": "the same control step repeated at one state (constant work, an untimed mj_step between "
                    "calls): the spread of this machine under the task's p99",
            "control_step_median_us": float(np.median([r["fixed_state"]["control_step"]["median_us"] for r in rounds])),
            "control_step_p99_us": float(np.median([r["fixed_state"]["control_step"]["p99_us"] for r in rounds])),
            "p99_over_median": float(np.median([r["fixed_state"]["p99_over_median"] for r in rounds])),
            "spread_over_repeats": [round(r["fixed_state"]["control_step"]["p99_us"], 3) for r in rounds],
        },
        "liquid": {
            "what": "median mj_step of the task with the full cup (20 liquid spheres) over the empty cup, same run",
            "mj_step_full_over_empty": float(np.median(liquid)),
            "spread_over_repeats": [round(x, 3) for x in liquid],
        },
        "repeats": repeats,
        "rounds": rounds,
        "machine": machine_facts() | {"load_average_start": list(load0), "load_average_end": list(load1)},
    }
