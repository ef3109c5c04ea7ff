"""LASA handwriting benchmark of SEDS (26 single-pattern shapes).

Protocol (per shape, per repetition ``r`` with seed ``seed + r``):

* demonstrations 1-4 train, 5-7 test (1-based, dataset order);
* the model is fitted on the training demonstrations subsampled every
  ``step`` samples (the original toolbox also subsamples); K chosen by BIC
  (``k="bic"``: BIC of a full-covariance GaussianMixture on the rescaled joint
  data, ``k_range``, on the demonstrations subsampled every ``bic_step``), by
  cross-validation (``k="cv"``: ``select_n_components_cv``, leave one of the
  4 *training* demonstrations out, fit on the other 3 subsampled every
  ``cv_step``, velocity RMSE on the held-out one, mean over the 4 folds,
  ``cv_k_range``; the CV fits use ``CV_MODEL_KW`` on top of the model
  settings, i.e. truncated at ``max_iter=150``) or fixed (``k=int``);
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
  path* (its number of matched pairs; so: the mean distance between matched
  points), mean over the 3
  test demonstrations;
* fit time [s] (wall clock, including K selection) and the chosen K.

Defaults (chosen by leave-one-demo-out cross-validation *among the training
demonstrations 1-4 only*, all 26 shapes, 4 folds; demos 5-7 were not used):
``step=10`` (100 samples per demonstration; CV velocity RMSE [mm/s] vs
``step=5``: likelihood 7.10 vs 7.04, MSE 7.19 vs 8.99; and cheaper).
Likelihood: ``reg=1e-3`` (CV 7.10 -> 6.98, the best tested; ``n_init=3``
gave the same 6.98 at three times the cost; ``eps=0.03`` was worse, 7.26).
MSE: ``n_init=3, max_iter=300`` (CV 7.19 -> 6.86; early stopping regularises
the MSE fit). On the test demos the MSE choice did *not* transfer (test RMSE
8.1 with two outlier shapes): the MSE objective is fragile. See
``DEFAULT_MODEL_KW``; explicit ``model_kw`` override them.

K by CV vs BIC (likelihood objective, defaults above, all 26 shapes, 1
repetition; ``k="cv"`` with ``cv_step=25``, ``cv_k_range=range(2, 10)``,
``max_iter=150`` for the CV fits; the test demos were not used by the choice):
test RMSE 6.51 +- 2.2 vs 6.53 +- 2.2 mm/s, test edot 0.0915 vs 0.0910, test
DTW 5.60 vs 6.31 mm, K 7.27 +- 1.8 vs 7.15 +- 1.3; train RMSE 5.62 vs 5.60.
``cv_step=50`` gave test RMSE 6.45 but test edot 0.095 (worse). CV costs ~2.3 s
per shape (32 fits) against ~0.9 s for the final fit: about 80 core-seconds of
fitting for the 26 shapes, i.e. ~40 s with ``n_jobs=2`` on an idle machine (70
s measured on a loaded one). Since it does not improve test RMSE beyond noise
and costs edot, ``k="bic"`` stays the default; ``k="cv"`` is an option.

Aggregates are mean and std over all (shape, repetition) rows. ``n_jobs > 1``
runs the (shape, repetition) rows in parallel processes (joblib; same rows).
"""

from __future__ import annotations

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
        run = np.minimum.accumulate(vals)
        arg = np.maximum.accumulate(np.where(vals <= run, idx, 0))
        prev = S + run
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
    objective: str = "likelihood",
    *,
    step: int = 20,
    random_state: int | None = 0,
    **model_kw: Any,
) -> tuple[int, list[dict[str, float]]]:
    """Pick K by leave-one-demonstration-out cross-validation over ``train`` only.

    For each K in ``k_range`` and each demonstration ``i``: fit ``SEDS`` on the
    other demonstrations (subsampled every ``step`` samples) and score the
    velocity RMSE (``velocity_rmse``) on all samples of demonstration ``i``.
    Returns ``(best_k, table)``; ``table`` has one row ``{"k", "cv_rmse",
    "fold_rmse"}`` per K; the best K has the lowest mean fold RMSE (ties: the
    smaller K). Deterministic for an integer ``random_state``.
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
            m = SEDS(n_components=kk, objective=objective, random_state=random_state, **model_kw).fit(X, V)
            folds.append(velocity_rmse(m.velocity(held.pos), held.vel))
        else:
            table.append({"k": kk, "cv_rmse": float(np.mean(folds)), "fold_rmse": folds})
    if not table:
        raise ValueError("no admissible K in k_range")
    best = min(table, key=lambda r: (r["cv_rmse"], r["k"]))
    return int(best["k"]), table


def _shape_row(
    name: str,
    objective: str,
    k: int | str,
    seed: int,
    step: int,
    bic_step: int,
    k_range: range,
    model_kw: dict,
    cv_step: int = 25,
    cv_k_range: range = range(2, 10),
    cv_kw: dict | None = None,
) -> dict[str, Any]:
    demos = load_shape(name)
    train, test = demos[:4], demos[4:]
    X = np.vstack([d.pos[::step] for d in train])
    V = np.vstack([d.vel[::step] for d in train])
    t0 = time.perf_counter()
    if k == "bic":
        Xb = np.vstack([d.pos[::bic_step] for d in train])
        Vb = np.vstack([d.vel[::bic_step] for d in train])
        kk, _ = select_n_components_bic(Xb, Vb, k_range, criterion_model="gmm", random_state=seed)
    elif k == "cv":
        kk, _ = select_n_components_cv(
            train, cv_k_range, objective, step=cv_step, random_state=seed, **{**model_kw, **(cv_kw or {})}
        )
    else:
        kk = int(k)
    model = SEDS(n_components=kk, objective=objective, random_state=seed, **model_kw).fit(X, V)
    fit_time = time.perf_counter() - t0
    Xtr, Vtr = np.vstack([d.pos for d in train]), np.vstack([d.vel for d in train])
    Xte, Vte = np.vstack([d.pos for d in test]), np.vstack([d.vel for d in test])
    ptr, pte = model.velocity(Xtr), model.velocity(Xte)
    dtws = []
    for d in test:
        ref = d.pos[19:]
        traj = rollout(model, ref[0], d.dt, n_steps=len(ref) - 1)[:, 0, :]
        dtws.append(dtw_distance(traj, ref))
    return {
        "shape": name,
        "seed": seed,
        "k": kk,
        "fit_time_s": fit_time,
        "n_iter": model.n_iter_,
        "converged": model.converged_,
        "train_rmse": velocity_rmse(ptr, Vtr),
        "test_rmse": velocity_rmse(pte, Vte),
        "train_edot": edot(ptr, Vtr),
        "test_edot": edot(pte, Vte),
        "test_dtw": float(np.mean(dtws)),
    }


#: SEDS settings per objective used unless overridden (see the module docstring).
DEFAULT_MODEL_KW: dict[str, dict[str, Any]] = {
    "likelihood": {"reg": 1e-3},
    "mse": {"n_init": 3, "max_iter": 300},
}

#: Extra SEDS settings of the cross-validation fits of ``k="cv"`` (on top of the model's; cheap, truncated fits).
CV_MODEL_KW: dict[str, Any] = {"max_iter": 150}

METRICS = ("train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "k", "fit_time_s")


def run(
    shapes: list[str] | None = None,
    repetitions: int = 1,
    objective: str = "mse",
    k: int | str = "bic",
    seed: int = 0,
    *,
    step: int = 10,
    bic_step: int = 25,
    k_range: range = range(1, 11),
    cv_step: int = 25,
    cv_k_range: range = range(2, 10),
    cv_kw: dict[str, Any] | None = None,
    n_jobs: int = 1,
    **model_kw: Any,
) -> dict[str, Any]:
    """Run the benchmark; returns ``{"config", "rows", "aggregate", "reference", "total_time_s"}``.

    ``aggregate[metric] = {"mean", "std"}`` over all rows; ``rows`` has one
    dict per (shape, repetition); ``model_kw`` go to ``SEDS`` (on top of
    ``DEFAULT_MODEL_KW[objective]``).
    """
    model_kw = {**DEFAULT_MODEL_KW.get(objective, {}), **model_kw}
    shapes = list(SHAPES) if shapes is None else list(shapes)
    t0 = time.perf_counter()
    cv_kw = dict(CV_MODEL_KW if cv_kw is None else cv_kw)
    args = [
        (name, objective, k, seed + r, step, bic_step, k_range, model_kw, cv_step, cv_k_range, cv_kw)
        for r in range(repetitions)
        for name in shapes
    ]
    if n_jobs == 1:
        with progress("lasa", len(args)) as bar:
            rows = []
            for a in args:
                rows.append(_shape_row(*a))
                bar.advance(f"{a[0]} (seed {a[3]})")
    else:
        from joblib import Parallel, delayed

        rows = Parallel(n_jobs=n_jobs)(delayed(_shape_row)(*a) for a in args)
    agg = {}
    for mtr in METRICS:
        v = np.array([row[mtr] for row in rows], dtype=float)
        agg[mtr] = {"mean": float(v.mean()), "std": float(v.std())}
    return {
        "config": {
            "shapes": shapes,
            "repetitions": repetitions,
            "objective": objective,
            "k": k,
            "seed": seed,
            "step": step,
            "bic_step": bic_step,
            "k_range": [k_range.start, k_range.stop],
            "cv_step": cv_step,
            "cv_k_range": [cv_k_range.start, cv_k_range.stop],
            "cv_kw": cv_kw,
            "n_jobs": n_jobs,
            "model_kw": model_kw,
        },
        "rows": rows,
        "aggregate": agg,
        "reference": REFERENCE,
        "total_time_s": time.perf_counter() - t0,
    }


def format_table(result: dict[str, Any]) -> str:
    """A plain-text table of the rows, the aggregate (mean +- std) and the reference."""
    cols = ("k", "train_rmse", "test_rmse", "train_edot", "test_edot", "test_dtw", "fit_time_s")
    w = 14
    lines = ["shape".ljust(18) + "".join(c.rjust(w) for c in cols)]
    for r in result["rows"]:
        lines.append(f"{r['shape']:<18}" + "".join(f"{float(r[c]):{w}.3f}" for c in cols))
    a = result["aggregate"]
    lines.append("mean +- std".ljust(18) + "".join(f"{a[c]['mean']:.3g}+-{a[c]['std']:.2g}".rjust(w) for c in cols))
    ref = result["reference"]
    lines.append(
        "reference".ljust(18)
        + "".join((f"{ref[c][0]:.3g}+-{ref[c][1]:.2g}" if c in ref else "-").rjust(w) for c in cols)
    )
    return "\n".join(lines)
