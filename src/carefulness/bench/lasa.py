"""LASA handwriting benchmark of SEDS (26 single-pattern shapes).

Protocol (per shape, per repetition ``r`` with seed ``seed + r``):

* demonstrations 1-4 train, 5-7 test (1-based, dataset order); the test
  demonstrations enter only :func:`evaluate`, after the fit;
* the model is fitted on the training demonstrations subsampled every
  ``step`` samples (the original toolbox also subsamples); K chosen by BIC
  (``k="bic"``: BIC of a full-covariance GaussianMixture on the rescaled joint
  data, ``k_range``, on the demonstrations subsampled every ``bic_step``), by
  cross-validation (``k="cv"``: :func:`select_n_components_cv`, leave one of
  the 4 *training* demonstrations out) or fixed (``k=int``);
* **velocity RMSE** [mm/s]: for each dimension, sqrt of the mean squared error
  of the predicted velocity at *all* the demonstration positions, then the
  mean over the 2 dimensions;
* **edot**: mean over samples of ``1 - cos(angle(predicted, demonstrated))``,
  over samples whose demonstrated velocity is non-zero (a zero prediction
  counts as cos = 0);
* **DTW** [mm]: a rollout (RK4, the test demonstration's dt, as many samples as
  the demonstration has left) from each test demonstration's 20th sample,
  against the demonstration from that sample on; dynamic time warping with a
  Euclidean point cost, *normalised by the length of the optimal warping
  path* (so: the mean distance between matched points), mean over the 3 test
  demonstrations;
* fit time: wall clock of fitting all (shape, repetition) rows, K selection
  included, over ``n_jobs`` processes (joblib), and the CPU seconds of each
  fit; the chosen K.

Every run also fits the **baseline**, the previous default settings
(:data:`BASELINE`: MSE objective, ``n_init=3``, ``max_iter=300``, ``P = I``),
on the same shapes in the same process, and reports ours / baseline ratios
beside the reference's published figures (:data:`REFERENCE`).

Default settings (:data:`DEFAULTS`) were selected by leave-one-demonstration-out
cross-validation among the training demonstrations 1-4 only (fit on 3, score
on the fourth, 4 folds, all 26 shapes); demonstrations 5-7 played no part. The
selection, its figures and the log of every look at the test figures are in
the README's LASA section.

Aggregates are mean and std over all (shape, repetition) rows.
"""

from __future__ import annotations

import os
import time
from typing import Any, Iterable

import numpy as np
from numpy.typing import NDArray

from carefulness.ds.lasa import SHAPES, Demo, load_shape
from carefulness.ds.rollout import rollout
from carefulness.ds.seds import SEDS, select_n_components_bic
from carefulness.progress import progress

#: Original SEDS on this split (MSE objective, K by BIC, 10 repetitions), as given.
REFERENCE = {
    "method": "original SEDS (MSE objective, K by BIC, demos 1-4 train / 5-7 test, 10 repetitions)",
    "train_rmse": (3.58, 1.21),
    "test_rmse": (6.34, 6.71),
    "train_edot": (0.066, 0.071),
    "test_edot": (0.099, 0.062),
    "k": (5.7, 2.2),
    "worst_shapes": ["Line", "JShape_2", "Zshape"],
}

#: The benchmark's settings (see the module docstring for how they were chosen):
#: ``k``, ``step``, ``bic_step``, ``k_range`` of the protocol, and ``model`` (SEDS parameters).
DEFAULTS: dict[str, Any] = {
    "k": "bic",
    "step": 10,
    "bic_step": 25,
    "k_range": (1, 11),
    "model": {"objective": "likelihood", "reg": 1e-3, "lyapunov": "data", "lyapunov_max_cond": 100.0},
}

#: The previous default settings, fitted in every run as the in-run baseline.
BASELINE: dict[str, Any] = {
    "k": "bic",
    "step": 10,
    "bic_step": 25,
    "k_range": (1, 11),
    "model": {"objective": "mse", "n_init": 3, "max_iter": 300},
}

METRICS = ("train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "k", "fit_cpu_s")


def dtw_distance(a: NDArray[np.float64], b: NDArray[np.float64]) -> float:
    """DTW between trajectories a (n, d) and b (m, d), Euclidean cost, divided by the warping-path length.

    Steps (1, 1), (1, 0), (0, 1). Row by row, the horizontal moves are a
    min-plus scan solved with a cumulative sum and ``minimum.accumulate``, so
    each row is vectorised; the path length (number of matched pairs) is
    carried along the optimal path.
    """
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    n, m = len(a), len(b)
    C = np.sqrt(np.sum((a[:, None, :] - b[None, :, :]) ** 2, axis=-1))
    idx = np.arange(m)
    # row 0: only horizontal moves from (0, 0)
    prev = np.cumsum(C[0])
    prev_len = idx + 1.0
    for i in range(1, n):
        c = C[i]
        diag = np.concatenate([[np.inf], prev[:-1]])
        diag_len = np.concatenate([[0.0], prev_len[:-1]])
        use_diag = diag <= prev
        t = c + np.where(use_diag, diag, prev)  # arrive at (i, j) from row i-1
        t_len = np.where(use_diag, diag_len, prev_len) + 1.0
        S = np.cumsum(c)
        vals = t - S  # D[i, j] = S_j + min_{l <= j} (t_l - S_l)
        run_ = np.minimum.accumulate(vals)
        arg = np.maximum.accumulate(np.where(vals <= run_, idx, 0))
        prev = S + run_
        prev_len = t_len[arg] + (idx - arg)
    return float(prev[-1] / prev_len[-1])


def velocity_rmse(pred: NDArray[np.float64], true: NDArray[np.float64]) -> float:
    """Per-dimension RMSE averaged over dimensions (same unit as the velocities)."""
    return float(np.mean(np.sqrt(np.mean((pred - true) ** 2, axis=0))))


def edot(pred: NDArray[np.float64], true: NDArray[np.float64]) -> float:
    """Mean of 1 - cos(angle) between predicted and true velocities (rows with |true| > 0)."""
    nt = np.linalg.norm(true, axis=1)
    npd = np.linalg.norm(pred, axis=1)
    ok = nt > 0
    cos = np.sum(pred[ok] * true[ok], axis=1) / np.maximum(nt[ok] * npd[ok], 1e-300)
    cos = np.where(npd[ok] > 0, cos, 0.0)
    return float(np.mean(1.0 - cos))


def select_n_components_cv(
    train: list[Demo],
    k_range: Iterable[int],
    *,
    step: int = 20,
    random_state: int | None = 0,
    **model_kw: Any,
) -> tuple[int, list[dict[str, Any]]]:
    """Pick K by leave-one-demonstration-out cross-validation over ``train`` only.

    For each K in ``k_range`` and each demonstration ``i``: fit ``SEDS`` on the
    other demonstrations (subsampled every ``step`` samples) and score the
    velocity RMSE (:func:`velocity_rmse`) on all samples of demonstration
    ``i``. Returns ``(best_k, table)``; ``table`` has one row ``{"k",
    "cv_rmse", "fold_rmse"}`` per K; the best K has the lowest mean fold RMSE
    (ties: the smaller K). Deterministic for an integer ``random_state``.
    """
    if len(train) < 2:
        raise ValueError("cross-validation needs at least 2 demonstrations")
    table: list[dict[str, Any]] = []
    for kk in k_range:
        kk = int(kk)
        folds = []
        for i, held in enumerate(train):
            rest = [d for j, d in enumerate(train) if j != i]
            X = np.vstack([d.pos[::step] for d in rest])
            V = np.vstack([d.vel[::step] for d in rest])
            if len(X) < max(2, kk):
                break
            m = SEDS(n_components=kk, random_state=random_state, **model_kw).fit(X, V)
            folds.append(velocity_rmse(m.velocity(held.pos), held.vel))
        else:
            table.append({"k": kk, "cv_rmse": float(np.mean(folds)), "fold_rmse": folds})
    if not table:
        raise ValueError("no admissible K in k_range")
    best = min(table, key=lambda r: (r["cv_rmse"], r["k"]))
    return int(best["k"]), table


def fit_shape(train: list[Demo], settings: dict[str, Any], seed: int) -> tuple[SEDS, dict[str, Any]]:
    """Fit SEDS to the training demonstrations ``train`` with ``settings`` (as :data:`DEFAULTS`).

    Touches nothing but ``train``. Returns ``(model, facts)``, facts
    ``{"k", "fit_cpu_s", "fit_wall_s", "n_iter", "converged"}`` (times include
    the choice of K).
    """
    step, k, model_kw = int(settings["step"]), settings["k"], dict(settings["model"])
    X = np.vstack([d.pos[::step] for d in train])
    V = np.vstack([d.vel[::step] for d in train])
    t0, c0 = time.perf_counter(), time.process_time()
    if k == "bic":
        bs = int(settings["bic_step"])
        Xb = np.vstack([d.pos[::bs] for d in train])
        Vb = np.vstack([d.vel[::bs] for d in train])
        kk, _ = select_n_components_bic(Xb, Vb, range(*settings["k_range"]), criterion_model="gmm", random_state=seed)
    elif k == "cv":
        cv_kw = {**model_kw, **settings.get("cv_model", {})}
        kk, _ = select_n_components_cv(train, range(*settings["cv_k_range"]), step=int(settings["cv_step"]),
                                       random_state=seed, **cv_kw)  # fmt: skip
    else:
        kk = int(k)
    model = SEDS(n_components=kk, random_state=seed, **model_kw).fit(X, V)
    facts = {"k": kk, "fit_cpu_s": time.process_time() - c0, "fit_wall_s": time.perf_counter() - t0,
             "n_iter": int(model.n_iter_), "converged": bool(model.converged_)}  # fmt: skip
    return model, facts


def evaluate(model: SEDS, train: list[Demo], test: list[Demo]) -> dict[str, float]:
    """Train and test velocity RMSE [mm/s] and edot, and the rollout DTW [mm] on the test demonstrations."""
    Xtr, Vtr = np.vstack([d.pos for d in train]), np.vstack([d.vel for d in train])
    Xte, Vte = np.vstack([d.pos for d in test]), np.vstack([d.vel for d in test])
    ptr, pte = model.velocity(Xtr), model.velocity(Xte)
    dtws = []
    for d in test:
        ref = d.pos[19:]
        traj = rollout(model, ref[0], d.dt, n_steps=len(ref) - 1)[:, 0, :]
        dtws.append(dtw_distance(traj, ref))
    return {
        "train_rmse": velocity_rmse(ptr, Vtr),
        "test_rmse": velocity_rmse(pte, Vte),
        "train_edot": edot(ptr, Vtr),
        "test_edot": edot(pte, Vte),
        "test_dtw": float(np.mean(dtws)),
    }


def _fit_job(name: str, settings: dict[str, Any], seed: int) -> tuple[SEDS, dict[str, Any]]:
    return fit_shape(load_shape(name)[:4], settings, seed)


def _eval_job(name: str, model: SEDS) -> dict[str, float]:
    demos = load_shape(name)
    return evaluate(model, demos[:4], demos[4:])


def _parallel(fn, args: list[tuple], n_jobs: int, label: str) -> list[Any]:
    if n_jobs == 1:
        out = []
        with progress(label, len(args)) as bar:
            for a in args:
                out.append(fn(*a))
                bar.advance(str(a[0]))
        return out
    from joblib import Parallel, delayed

    return Parallel(n_jobs=n_jobs)(delayed(fn)(*a) for a in args)


def run_settings(shapes: list[str], settings: dict[str, Any], repetitions: int, seed: int, n_jobs: int,
                 label: str = "lasa") -> dict[str, Any]:  # fmt: skip
    """Fit every (shape, repetition) row with ``settings`` (timed), then evaluate them; rows and aggregates."""
    jobs = [(name, settings, seed + r) for r in range(repetitions) for name in shapes]
    t0 = time.perf_counter()
    fitted = _parallel(_fit_job, jobs, n_jobs, f"{label}: fit")
    fit_wall = time.perf_counter() - t0
    scores = _parallel(_eval_job, [(name, m) for (name, _, _), (m, _) in zip(jobs, fitted)], n_jobs,
                       f"{label}: evaluate")  # fmt: skip
    rows = [{"shape": name, "seed": s, **facts, **sc} for (name, _, s), (_, facts), sc in zip(jobs, fitted, scores)]
    agg = {}
    for mtr in METRICS:
        v = np.array([row[mtr] for row in rows], dtype=float)
        agg[mtr] = {"mean": float(v.mean()), "std": float(v.std()), "median": float(np.median(v))}
    return {"settings": settings, "rows": rows, "aggregate": agg, "fit_wall_s": fit_wall,
            "fit_cpu_s": float(sum(r["fit_cpu_s"] for r in rows))}  # fmt: skip


def settings_with(base: dict[str, Any], **overrides: Any) -> dict[str, Any]:
    """``base`` with protocol keys (k, step, bic_step, k_range, cv_*) and SEDS parameters overridden."""
    protocol = {"k", "step", "bic_step", "k_range", "cv_step", "cv_k_range", "cv_model"}
    out = {**base, "model": dict(base["model"])}
    for key, value in overrides.items():
        if value is None:
            continue
        if key in protocol:
            out[key] = value
        else:
            out["model"][key] = value
    if out.get("k") == "cv":
        out.setdefault("cv_step", 25)
        out.setdefault("cv_k_range", (2, 10))
        out.setdefault("cv_model", {"max_iter": 150})
    return out


def run(
    shapes: list[str] | None = None,
    repetitions: int = 1,
    seed: int = 0,
    *,
    n_jobs: int = 2,
    baseline: bool = True,
    **overrides: Any,
) -> dict[str, Any]:
    """Run the benchmark with :data:`DEFAULTS` (``overrides``: see :func:`settings_with`).

    Returns ``{"config", "rows", "aggregate", "fit_wall_s", "fit_cpu_s",
    "reference", "baseline", "ratios", "load", "total_time_s"}``:
    ``aggregate[metric] = {"mean", "std", "median"}`` over all rows; ``rows``
    one dict per (shape, repetition); ``baseline`` the same for
    :data:`BASELINE` (measured in this run; None if ``baseline=False``);
    ``ratios`` ours / baseline and ours / reference of the mean figures.
    """
    shapes = list(SHAPES) if shapes is None else list(shapes)
    settings = settings_with(DEFAULTS, **overrides)
    load0 = os.getloadavg()
    t0 = time.perf_counter()
    ours = run_settings(shapes, settings, repetitions, seed, n_jobs, "lasa")
    base = run_settings(shapes, BASELINE, repetitions, seed, n_jobs, "lasa baseline") if baseline else None
    ratios: dict[str, dict[str, float]] = {"vs_reference": {}, "vs_baseline": {}}
    for mtr in ("train_rmse", "test_rmse", "train_edot", "test_edot", "k"):
        ratios["vs_reference"][mtr] = ours["aggregate"][mtr]["mean"] / REFERENCE[mtr][0]
    if base is not None:
        for mtr in METRICS:
            ratios["vs_baseline"][mtr] = ours["aggregate"][mtr]["mean"] / base["aggregate"][mtr]["mean"]
        ratios["vs_baseline"]["fit_wall_s"] = ours["fit_wall_s"] / base["fit_wall_s"]
    return {
        "config": {"shapes": shapes, "repetitions": repetitions, "seed": seed, "n_jobs": n_jobs, **settings},
        "rows": ours["rows"],
        "aggregate": ours["aggregate"],
        "fit_wall_s": ours["fit_wall_s"],
        "fit_cpu_s": ours["fit_cpu_s"],
        "reference": REFERENCE,
        "baseline": base,
        "ratios": ratios,
        "load": {"loadavg_1min_start": load0[0], "loadavg_1min_end": os.getloadavg()[0], "cpu_count": os.cpu_count()},
        "total_time_s": time.perf_counter() - t0,
    }


def format_table(result: dict[str, Any]) -> str:
    """A plain-text table of the rows, the aggregate (mean +- std), the baseline and the reference."""
    cols = ("k", "train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "fit_cpu_s")
    w = 14
    lines = ["shape".ljust(18) + "".join(c.rjust(w) for c in cols)]
    for r in result["rows"]:
        lines.append(f"{r['shape']:<18}" + "".join(f"{float(r[c]):{w}.3f}" for c in cols))

    def agg_line(label: str, a: dict[str, Any]) -> str:
        return label.ljust(18) + "".join(f"{a[c]['mean']:.3g}+-{a[c]['std']:.2g}".rjust(w) for c in cols)

    lines.append(agg_line("mean +- std", result["aggregate"]))
    if result.get("baseline"):
        lines.append(agg_line("baseline", result["baseline"]["aggregate"]))
    ref = result["reference"]
    lines.append(
        "reference".ljust(18)
        + "".join((f"{ref[c][0]:.3g}+-{ref[c][1]:.2g}" if c in ref else "-").rjust(w) for c in cols)
    )
    lines.append(f"fit wall clock, all rows: {result['fit_wall_s']:.1f} s"
                 + (f" (baseline {result['baseline']['fit_wall_s']:.1f} s)" if result.get("baseline") else ""))  # fmt: skip
    return "\n".join(lines)


def markdown_table(result: dict[str, Any]) -> str:
    """The README's LASA table (Markdown) from a :func:`run` result (or its JSON): ours, the baseline, the reference.

    Mean ± s.d. over the rows; fit time is the wall clock of fitting all rows
    with ``n_jobs`` processes, and the CPU seconds summed over the fits.
    """

    def ms(a: dict[str, Any], key: str, fmt: str) -> str:
        return f"{a[key]['mean']:{fmt}} ± {a[key]['std']:{fmt}}"

    def line(label: str, part: dict[str, Any], n_jobs: int) -> str:
        a = part["aggregate"]
        cells = [ms(a, "k", ".1f"), ms(a, "train_rmse", ".2f"), ms(a, "test_rmse", ".2f"), ms(a, "train_edot", ".3f"),
                 ms(a, "test_edot", ".3f"), ms(a, "test_dtw", ".1f"),
                 f"{part['fit_wall_s']:.1f} s ({n_jobs} processes; {part['fit_cpu_s']:.0f} CPU s)"]  # fmt: skip
        return f"| {label} | " + " | ".join(cells) + " |"

    cfg = result["config"]
    m = cfg["model"]
    ours = f"ours: {m['objective']}" + (f" (NLL weight {m['likelihood_weight']:g})" if m["objective"] == "mixed" else "")
    ours += f", P {m.get('lyapunov', 'identity')}, reg {m.get('reg', 1e-4):g}, K {cfg['k']}"
    if cfg["k"] == "bic":
        ours += f" in [{cfg['k_range'][0]}, {cfg['k_range'][1] - 1}]"
    lines = [
        "| model | K | train RMSE | test RMSE | train edot | test edot | DTW | fit, all shapes |",
        "|---|---|---|---|---|---|---|---|",
        line(ours, result, cfg["n_jobs"]),
    ]
    if result.get("baseline"):
        lines.append(line("previous defaults (MSE, n_init 3, max_iter 300, P = I), same run", result["baseline"], cfg["n_jobs"]))
    ref = result["reference"]
    lines.append(
        "| original SEDS (MSE, published, 10 repetitions) | "
        + " | ".join(f"{ref[c][0]:{f}} ± {ref[c][1]:{f}}" for c, f in
                     (("k", ".1f"), ("train_rmse", ".2f"), ("test_rmse", ".2f"), ("train_edot", ".3f"), ("test_edot", ".3f")))
        + " | | |"
    )  # fmt: skip
    return "\n".join(lines)
