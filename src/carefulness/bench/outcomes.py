"""Two robot outcome tables compared within stated tolerances (the speed work must not change outcomes).

``compare(before, after)`` reads two ``results/report/robot_outcomes.csv``
(one row per trial) and checks, trial by trial, the figures the robot stage
reports against :data:`TOLERANCES`: the decided mode and the torque
violations and fallbacks exactly; whether the cup was placed, and the number
of spilled spheres, exactly in all but :data:`MAX_SPILL_CHANGES` trials
(a sphere on the edge of its cone may go either way when the physics'
rounding changes), with the mean spilled fraction per condition and mode
within ``spilled_fraction_mean``; the peak tilts within half a degree and
the cup's final position within 2 cm (placed means within 3) in all but
:data:`FRACTION_BEYOND` of the trials, and within :data:`CAPS` in every one
(a grasp is a contact event: a microscopic change can move one trial's cup a
little more, never the table). The planned duration
must be equal; the measured completion time (new) is reported, not compared
with the old, planned one.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from carefulness.errors import CarefulnessError

__all__ = ["CAPS", "FRACTION_BEYOND", "KEY", "MAX_SPILL_CHANGES", "TOLERANCES", "compare"]

KEY = ("participant", "object", "condition", "trial")
#: Absolute tolerance per column (per trial).
TOLERANCES: dict[str, float] = {
    "peak_cup_tilt_deg": 0.5,
    "peak_gripper_tilt_deg": 0.5,
    "cup_final_tilt_deg": 0.5,
    "cup_error_m": 0.02,
    "spilled_fraction_mean": 0.02,  # per (condition, mode) group
}
#: Share of the trials that may exceed a per-trial tolerance (never its cap).
FRACTION_BEYOND = 0.02
#: The most any one trial may differ [same units].
CAPS: dict[str, float] = {
    "peak_cup_tilt_deg": 2.0,
    "peak_gripper_tilt_deg": 2.0,
    "cup_final_tilt_deg": 2.0,
    "cup_error_m": 0.03,
}
#: Trials whose spilled-sphere count or placed flag may differ.
MAX_SPILL_CHANGES = 2
_EXACT = ("mode", "torque_violations", "n_fallbacks", "n_spheres")


def _read(path: Path) -> dict[tuple[str, ...], dict[str, Any]]:
    import polars as pl

    try:
        df = pl.read_csv(path, infer_schema_length=None, schema_overrides={k: pl.String for k in KEY})
    except (OSError, pl.exceptions.PolarsError) as exc:
        raise CarefulnessError(f"{path}: cannot read the outcome table ({exc})") from None
    missing = [c for c in (*KEY, *_EXACT, *TOLERANCES) if c not in df.columns and c != "spilled_fraction_mean"]
    if missing:
        raise CarefulnessError(f"{path}: not a robot outcome table (missing {', '.join(missing)})")
    return {tuple(r[k] for k in KEY): r for r in df.iter_rows(named=True)}


def compare(before: Path, after: Path) -> dict[str, Any]:
    """The comparison as a dict: per-column worst differences, the trials that changed, ``ok``."""
    a, b = _read(Path(before)), _read(Path(after))
    if sorted(a) != sorted(b):
        raise CarefulnessError(f"{after}: not the same trials as {before}")
    keys = sorted(a)
    out: dict[str, Any] = {"n_trials": len(keys), "tolerances": dict(TOLERANCES), "caps": dict(CAPS),
                           "fraction_beyond": FRACTION_BEYOND, "max_spill_changes": MAX_SPILL_CHANGES, "failures": []}
    for col in _EXACT:
        bad = [k for k in keys if a[k][col] != b[k][col]]
        if bad:
            out["failures"].append(f"{col} differs in {len(bad)} trials, e.g. {'/'.join(bad[0])}")
    worst = {}
    for col, tol in TOLERANCES.items():
        if col == "spilled_fraction_mean":
            continue
        d = np.array([abs(float(a[k][col]) - float(b[k][col])) for k in keys])
        worst[col] = float(d.max()) if d.size else 0.0
        beyond = [("/".join(keys[i]), round(float(d[i]), 4)) for i in np.flatnonzero(d > tol)]
        out.setdefault("beyond_tolerance", {})[col] = beyond
        if len(beyond) > FRACTION_BEYOND * len(keys):
            out["failures"].append(f"{col}: {len(beyond)} trials beyond {tol} (more than {FRACTION_BEYOND:.0%})")
        if d.size and d.max() > CAPS[col]:
            i = int(d.argmax())
            out["failures"].append(f"{col}: {d.max():.4g} > {CAPS[col]} at {'/'.join(keys[i])}")
    # Only when both tables have the column (it was added after the speed work's "before" table): a change of the
    # code must not make the robot touch the table or the shelf.
    if all("env_contact_steps" in next(iter(t.values())) for t in (a, b)):
        touched = [k for k in keys if (a[k]["env_contact_steps"] > 0) != (b[k]["env_contact_steps"] > 0)]
        if touched:
            out["failures"].append(f"whether the robot touched the furniture differs in {len(touched)} trials, "
                                   f"e.g. {'/'.join(touched[0])}")
    changed = [k for k in keys if a[k]["n_spilled"] != b[k]["n_spilled"] or a[k]["placed"] != b[k]["placed"]]
    out["spill_or_placed_changed"] = ["/".join(k) for k in changed]
    if len(changed) > MAX_SPILL_CHANGES:
        out["failures"].append(f"spilled spheres or placed changed in {len(changed)} trials (> {MAX_SPILL_CHANGES})")
    groups: dict[tuple[str, str], list[tuple[float, float]]] = {}
    for k in keys:
        groups.setdefault((a[k]["condition"], a[k]["mode"]), []).append(
            (float(a[k]["spilled_fraction"]), float(b[k]["spilled_fraction"])))
    means = {}
    for g, v in sorted(groups.items()):
        x = np.array(v)
        means["/".join(g)] = {"before": float(x[:, 0].mean()), "after": float(x[:, 1].mean())}
        if abs(x[:, 0].mean() - x[:, 1].mean()) > TOLERANCES["spilled_fraction_mean"]:
            out["failures"].append(f"mean spilled fraction of {'/'.join(g)}: {x[:, 0].mean():.3f} -> {x[:, 1].mean():.3f}")
    out["spilled_fraction_mean"] = means
    out["worst_abs_difference"] = worst
    if "planned_duration_s" in next(iter(b.values())):
        planned_before = "planned_duration_s" if "planned_duration_s" in next(iter(a.values())) else "completion_time_s"
        d = max(abs(float(a[k][planned_before]) - float(b[k]["planned_duration_s"])) for k in keys)
        worst["planned_duration_s"] = d
        if d > 1e-3:
            out["failures"].append(f"planned duration changed by {d:.4g} s")
        c = np.array([float(b[k]["completion_time_s"]) for k in keys])
        p = np.array([float(b[k]["planned_duration_s"]) for k in keys])
        out["measured_completion_minus_planned_s"] = {"median": float(np.median(c - p)), "min": float((c - p).min()),
                                                      "max": float((c - p).max())}
    out["ok"] = not out["failures"]
    return out
