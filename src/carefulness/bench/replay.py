"""Per-trial cost of the closed loop, split into classifier, controller and physics.

For a sample of trials (from ``results/trials.parquet`` when given, else
synthetic reaches), times the paper classifier's streaming ``step`` over the
trial at the capture rate, then one simulated pick and place (physics and control every
:data:`~carefulness.robot.model.TIMESTEP`) in the
decided mode and the trial's fill (the library's default modes and task
timing, which a test keeps equal to ``workflow/config.yaml``), whose result
carries the summed wall time of the control steps (Pinocchio + QP) and of
``mj_step``; the rest of the simulation's time (``other_s``) is the loop's
own bookkeeping (references, outcome measurements, the sampled track).

Reported as medians over trials, with the share of each part, and as ratios
to two baselines of the same process: the trial's own ``mj_step`` calls (the
bare physics of the same task: everything else is overhead on it), and a
bare ``mj_step`` of the same scene with the arm at rest (the median of 1000,
measured just before each trial), times the trial's number of steps (what
the task's physics costs over a resting scene: the
liquid and the contacts). The robot stage also records the run (Rerun) and
starts a process per participant: ``stage robot`` logs each trial's split.
"""

from __future__ import annotations

import platform
import time
from pathlib import Path
from typing import Any

import numpy as np


def _trials(trials: Path | None, n: int, seed: int) -> list[tuple[str, np.ndarray, np.ndarray, str]]:
    """(key, x, xdot, condition) for up to ``n`` trials, drawn reproducibly."""
    if trials is not None:
        import polars as pl

        from carefulness.io.tables import read_parquet
        from carefulness.schema import TRIALS, names

        df = read_parquet(trials, names(TRIALS)).filter(pl.col("label").is_not_null())
        keys = sorted({tuple(r) for r in df.select("participant", "object", "condition", "trial").iter_rows()})
        rng = np.random.default_rng(seed)
        pick = sorted(rng.choice(len(keys), size=min(n, len(keys)), replace=False).tolist())
        out = []
        for i in pick:
            p, o, c, t = keys[i]
            g = df.filter((pl.col("participant") == p) & (pl.col("object") == o)
                          & (pl.col("condition") == c) & (pl.col("trial") == t)).sort("step")
            out.append((f"{p}/{o}/{c}/{t}", g["x"].to_numpy(), g["xdot"].to_numpy(), c))
        return out
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        T = rng.uniform(0.6, 1.6)
        d = rng.uniform(0.1, 0.35)
        tt = np.arange(0.0, T, 1 / 120) / T
        s = 10 * tt**3 - 15 * tt**4 + 6 * tt**5
        sd = (30 * tt**2 - 60 * tt**3 + 30 * tt**4) / T
        out.append((f"synthetic/{i}", d * (1 - s), -d * sd, "full" if i % 2 else "empty"))
    return out


def run(models: list[Any] | None = None, trials: Path | None = None, n_trials: int = 12, seed: int = 0,
        eps: float = 4.0, dt: float = 1 / 120) -> dict[str, Any]:
    """Time ``n_trials`` trials end to end; returns medians, shares and ratios (see module doc)."""
    import mujoco

    from carefulness.belief import PaperClassifier
    from carefulness.robot.model import CONTROL_PERIOD, TIMESTEP
    from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
    from carefulness.robot.pick_place import FILL_LEVELS, simulate_pick_place
    from carefulness.robot.scene import DEFAULT_CUP_POS, DEFAULT_PLACE_POS, build_scene
    from carefulness.robot.trajectory import TaskParams

    if models is None:
        from carefulness.bench.classifier import ReachGMR

        models = [ReachGMR(0.9), ReachGMR(0.55)]
    clf = PaperClassifier(models, eps=eps, dt=dt)
    from carefulness.robot.liquid import LiquidParams

    bare_scenes = {}
    for fill, liquid in (("empty", None), ("full", LiquidParams())):
        scene = build_scene(liquid=liquid)
        bare_scenes[fill] = (scene, mujoco.MjData(scene.model))
    bare_scenes["half"] = bare_scenes["full"]

    def bare_step_s(fill: str, n: int = 1000) -> float:
        """Median [s] of ``n`` bare ``mj_step`` calls of the resting scene, measured now (these machines'
        speed drifts within a run: each trial gets its own baseline, taken just before it)."""
        scene, d = bare_scenes[fill]
        scene.reset(d)
        ts = np.empty(n)
        perf = time.perf_counter
        for i in range(n):
            t0 = perf()
            mujoco.mj_step(scene.model, d)
            ts[i] = perf() - t0
        return float(np.median(ts))

    task = TaskParams()
    rows = []
    for key, x, xd, cond in _trials(trials, n_trials, seed):
        clf.reset()
        t0 = time.perf_counter()
        for a, b in zip(x.tolist(), xd.tolist()):
            clf.step(a, b)
        t_clf = time.perf_counter() - t0
        mode = "careful" if clf.beliefs[1] >= clf.beliefs[0] else "not_careful"
        fill = cond if cond in FILL_LEVELS else "empty"
        bare_s = bare_step_s(fill)
        t0 = time.perf_counter()
        res = simulate_pick_place(CAREFUL if mode == "careful" else NOT_CAREFUL, FILL_LEVELS[fill],
                                  DEFAULT_CUP_POS, DEFAULT_PLACE_POS, task_params=task, with_track=False)
        t_total = time.perf_counter() - t0
        ctrl, phys = res.controller_time_s, res.physics_time_s
        rows.append({
            "trial": key, "mode": mode, "fill": fill, "capture_steps": int(x.size), "physics_steps": res.n_steps,
            "control_steps": res.n_control_steps,
            "classifier_s": t_clf, "controller_s": ctrl, "physics_s": phys,
            "robot_total_s": t_total, "other_s": t_total - ctrl - phys,
            "baseline_bare_mj_step_s": bare_s * res.n_steps,
            "control_median_us": res.control_median_us, "mj_step_median_us": res.physics_median_us,
            "qp_proxsuite_share": res.qp_proxsuite_steps / res.n_control_steps,
        })
    parts = ("classifier_s", "controller_s", "physics_s", "robot_total_s", "other_s", "baseline_bare_mj_step_s")
    med = {k: float(np.median([r[k] for r in rows])) for k in parts}
    total = med["classifier_s"] + med["robot_total_s"]
    return {
        "what": "per-trial cost of replay: classifier (streaming, capture rate), controller (Pinocchio + QP, every "
                "control period), physics (mj_step), other (the simulation loop's bookkeeping); medians over trials",
        "timestep_s": TIMESTEP,
        "control_period_s": CONTROL_PERIOD,
        "n_trials": len(rows),
        "median_per_trial_s": med,
        "share_of_trial": {k: med[k] / total for k in ("classifier_s", "controller_s", "physics_s", "other_s")},
        # per trial, then the median: the trial's own mj_step calls are the bare physics of the same task
        "ratio_to_physics_of_same_task": {
            k: float(np.median([r[k] / r["physics_s"] for r in rows])) for k in ("controller_s", "other_s", "robot_total_s")},
        "ratio_to_bare_mj_step": {
            k: float(np.median([r[k] / r["baseline_bare_mj_step_s"] for r in rows]))
            for k in ("controller_s", "physics_s", "robot_total_s")},
        "baseline": {"bare_mj_step_us": {f: float(np.median([r["baseline_bare_mj_step_s"] / r["physics_steps"]
                                                               for r in rows if r["fill"] == f])) * 1e6
                                         for f in ("empty", "full") if any(r["fill"] == f for r in rows)}},
        "rows": rows,
        "machine": {"python": platform.python_version()},
    }
