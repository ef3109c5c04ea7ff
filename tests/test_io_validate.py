"""Plausibility of a capture (io/validate.check_plausible): positions in the capture volume, speed and
acceleration a human arm can reach, on robust statistics so that a marker glitch is no rejection.

File-level cases use the real reader on real formats (the demo cohort's files, edited as a faulty
export would be, and the real Motive fixture); the algorithm's cases use samples built here.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from _cohort import truth_rejects
from carefulness.errors import LogFormatError
from carefulness.io import read_trial
from carefulness.io.layout import identity_from_path
from carefulness.io.validate import Plausibility, Samples, check_plausible, motion_over_baseline, sustained_excess
from carefulness.pipeline.ingest import plausibility_limits, reader_limits
from carefulness.trial import TrialId

REPO = Path(__file__).resolve().parents[1]
LOGS = REPO / "logs"
CFG = yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))
LIMITS = plausibility_limits(CFG)
FIXTURE = REPO / "tests" / "fixtures" / "motive" / "take_format_1.21_meters.csv"
HINT_UNIT = "is the file in a length unit or at a frame rate it does not state?"


def _tasks() -> dict[str, str]:
    with (LOGS / "participants.tsv").open(encoding="utf-8") as fh:
        return {r["participant"]: r["task"] for r in csv.DictReader(fh, delimiter="\t")}


def _read(path: Path, *, plausible: bool, body: str = "wrist", ident: TrialId | None = None):
    limits = reader_limits(CFG)
    if not plausible:
        limits["plausibility"] = None
    ident = ident or identity_from_path(path, LOGS) or TrialId("p", "o", "full", "1")
    return read_trial(path, body=body, identity=ident, **limits)


def _outcome(path: Path, *, plausible: bool, body: str) -> str:
    try:
        _read(path, plausible=plausible, body=body)
    except LogFormatError as err:
        return str(err)
    return "accepted"


# --------------------------------------------------------------------------- the shipped limits


def test_limits_come_from_the_config() -> None:
    assert LIMITS == Plausibility(
        max_abs_position_m=CFG["ingest"]["max_abs_position_m"], max_speed_m_s=CFG["ingest"]["max_speed_m_s"],
        max_accel_m_s2=CFG["ingest"]["max_accel_m_s2"], baseline_s=CFG["ingest"]["plausibility_baseline_s"],
        window_s=CFG["ingest"]["plausibility_window_s"])
    assert reader_limits(CFG)["plausibility"] == LIMITS


def test_every_demo_file_and_the_real_fixture_get_the_same_verdict_with_the_plausibility_check() -> None:
    """The cohort's glitches (up to 40 cm in one frame), frozen markers, dropouts, millimetre files and C3D
    all pass; the files rejected on purpose keep their reason."""
    tasks = _tasks()
    bodies = {"handover": CFG["tasks"]["handover"]["body"], "pick-place": CFG["tasks"]["pick-place"]["body"]}
    files = sorted(p for p in LOGS.glob("*/*/*/*.*"))
    assert len(files) > 200
    differ, accepted = [], 0
    for f in files:
        body = bodies[tasks[f.relative_to(LOGS).parts[0]]]
        with_check, without = _outcome(f, plausible=True, body=body), _outcome(f, plausible=False, body=body)
        accepted += with_check == "accepted"
        if with_check != without:
            differ.append((str(f), with_check))
    assert differ == []
    # the files the cohort makes ingest reject on purpose (the others it rejects, kinematics does)
    assert accepted == len(files) - len(truth_rejects(_tasks(), "ingest"))
    assert _outcome(FIXTURE, plausible=True, body="Rigid Body 1") == "accepted"


def test_the_demo_cohort_is_far_inside_the_limits() -> None:
    """The margins the config's comments quote: sustained speed and acceleration well below the limits,
    while single-frame values (glitches) go far beyond them."""
    tasks = _tasks()
    worst = {"speed": 0.0, "accel": 0.0, "raw_speed": 0.0, "raw_accel": 0.0}
    for f in sorted(LOGS.glob("p0[13]/*/*/*.*")):
        body = CFG["tasks"][tasks[f.relative_to(LOGS).parts[0]]]["body"]
        try:
            tr = _read(f, plausible=True, body=body)
        except LogFormatError:
            continue
        s = Samples(t=tr.t, position=tr.position, orientation=None, frame=tr.frame, rate_hz=tr.rate_hz,
                    body=body, source_format=tr.source_format)
        m = motion_over_baseline(s, LIMITS.baseline_s)
        worst["raw_speed"] = max(worst["raw_speed"], float(np.nanmax(m.speed)))
        worst["raw_accel"] = max(worst["raw_accel"], float(np.nanmax(m.accel)))
        for name, v, lim in (("speed", m.speed, LIMITS.max_speed_m_s), ("accel", m.accel, LIMITS.max_accel_m_s2)):
            # the largest limit that would still be broken somewhere: bisect on sustained_excess
            lo, hi = 0.0, lim
            while hi - lo > 1e-3 * lim:
                mid = (lo + hi) / 2
                lo, hi = (mid, hi) if sustained_excess(m.t, v, mid, LIMITS.window_s) else (lo, mid)
            worst[name] = max(worst[name], hi)
    assert worst["speed"] < LIMITS.max_speed_m_s / 8 and worst["accel"] < LIMITS.max_accel_m_s2 / 8, worst
    assert worst["raw_accel"] > LIMITS.max_accel_m_s2, worst  # a naive per-sample check would reject glitches


# --------------------------------------------------------------------------- issue 14, case 1: offsets of 1e9 m


def _offset_motive(src: Path, dst: Path, column: int, offset: float) -> None:
    lines = src.read_text(encoding="utf-8").split("\n")
    out = []
    for i, line in enumerate(lines):
        fields = line.split(",")
        if i >= 7 and len(fields) > column and fields[column]:
            fields[column] = f"{float(fields[column]) + offset:.6f}"
        out.append(",".join(fields))
    dst.write_text("\n".join(out), encoding="utf-8")


def _offset_legacy(src: Path, dst: Path, offset: float, *, time_scale: float = 1.0) -> None:
    rows = [r.split(",") for r in src.read_text(encoding="utf-8").splitlines()]
    dst.write_text("".join(f"{float(t) * time_scale:.6f},{float(x) + offset:.6f},{y},{z}\n"
                           for t, x, y, z in rows), encoding="utf-8")


def test_motive_export_offset_by_1e9_m_is_rejected_with_line_value_and_limit(tmp_path: Path) -> None:
    src = LOGS / "p01" / "red-cup" / "full" / "1.csv"
    bad = tmp_path / "p01" / "red-cup" / "full" / "1.csv"
    bad.parent.mkdir(parents=True)
    # the wrist's Position X is column 6 (Frame, Time, Rotation X Y Z W, Position X ...); data from line 8
    assert src.read_text(encoding="utf-8").split("\n")[6].split(",")[6] == "X"
    _offset_motive(src, bad, 6, 1e9)
    first_x = float(src.read_text(encoding="utf-8").split("\n")[7].split(",")[6])
    with pytest.raises(LogFormatError) as info:
        _read(bad, plausible=True)
    assert str(info.value) == (
        f"{bad}:8: position x = {1e9 + first_x:.3f} m is outside the capture volume "
        "(|x|, |y|, |z| <= ingest.max_abs_position_m = 20 m); is the file offset, or in a length unit it "
        "does not state?")
    assert info.value.line == 8


def test_legacy_csv_offset_by_1e9_m_is_rejected_with_line_value_and_limit(tmp_path: Path) -> None:
    src = LOGS / "p03" / "red-cup" / "full" / "1_right.csv"
    bad = tmp_path / "1_right.csv"
    _offset_legacy(src, bad, 1e9)
    first_x = float(src.read_text(encoding="utf-8").splitlines()[0].split(",")[1])
    with pytest.raises(LogFormatError) as info:
        _read(bad, plausible=True)
    assert str(info.value) == (
        f"{bad}:1: position x = {1e9 + first_x:.3f} m is outside the capture volume "
        "(|x|, |y|, |z| <= ingest.max_abs_position_m = 20 m); is the file offset, or in a length unit it "
        "does not state?")


def test_an_offset_in_the_middle_of_a_file_names_its_first_line(tmp_path: Path) -> None:
    src = LOGS / "p03" / "red-cup" / "full" / "1_right.csv"
    rows = src.read_text(encoding="utf-8").splitlines()
    t, x, y, z = rows[99].split(",")
    rows[99] = f"{t},{x},{y},{float(z) - 25.0:.6f}"
    bad = tmp_path / "1_right.csv"
    bad.write_text("\n".join(rows) + "\n", encoding="utf-8")
    with pytest.raises(LogFormatError, match=rf"^{bad}:100: position z = {float(z) - 25.0:.3f} m is outside"):
        _read(bad, plausible=True)


def test_a_c3d_file_outside_the_volume_names_the_frame(tmp_path: Path) -> None:
    src = LOGS / "p05" / "plastic-cup" / "empty" / "1.c3d"
    tr = _read(src, plausible=True)
    s = Samples(t=tr.t, position=tr.position * 1000.0, orientation=None, frame=tr.frame, rate_hz=tr.rate_hz,
                body="wrist", source_format="c3d", lines=None)  # millimetres taken for metres
    first = int(np.flatnonzero(np.isfinite(s.position).all(axis=1) & (np.abs(s.position) > 20).any(axis=1))[0])
    with pytest.raises(LogFormatError, match=rf"^{src}: position [xyz] = -?[0-9.]+ m at frame "
                                             rf"{int(tr.frame[first])} is outside the capture volume"):
        check_plausible(s, src, LIMITS)


# --------------------------------------------------------------------------- speed and acceleration


def test_a_frame_rate_10x_too_high_is_rejected_on_the_acceleration(tmp_path: Path) -> None:
    """Time stamps 10x too short (a rate the file does not state): 10x the speed, 100x the acceleration."""
    src = LOGS / "p03" / "red-cup" / "empty" / "1_right.csv"  # a whole handover (5_right is near-static)
    bad = tmp_path / "1_right.csv"
    _offset_legacy(src, bad, 0.0, time_scale=0.1)
    with pytest.raises(LogFormatError) as info:
        _read(bad, plausible=True)
    msg = str(info.value)
    assert msg.startswith(f"{bad}:") and info.value.line is not None
    assert " m/s^2 (median over the 0.5 s from t = " in msg and msg.startswith(f"{bad}:{info.value.line}: acceleration ")
    assert msg.endswith(f"is above ingest.max_accel_m_s2 = 50 m/s^2, more than a human arm does; {HINT_UNIT}")
    assert _outcome(src, plausible=True, body="wrist") == "accepted"


def _line_samples(t: np.ndarray, pos: np.ndarray, first_line: int = 1) -> Samples:
    return Samples(t=t, position=pos, orientation=None, frame=np.arange(t.size), rate_hz=120.0, body="wrist",
                   source_format="legacy-csv", lines=np.arange(first_line, first_line + t.size))


def test_sustained_speed_is_rejected_with_the_window_start_its_median_and_the_limit() -> None:
    t = np.arange(240) / 120.0
    v = np.where((t >= 0.5) & (t < 1.5), 12.0, 0.0)  # 12 m/s for one second, along x
    x = np.cumsum(v) / 120.0 - 6.0
    s = _line_samples(t, np.stack([x, np.zeros_like(x), np.ones_like(x)], axis=1), first_line=8)
    with pytest.raises(LogFormatError) as info:
        check_plausible(s, "f.csv", LIMITS)
    # the first window whose median is the highest (12 m/s) is named: it starts just before the fast second
    line = info.value.line
    assert line is not None and 0.4 <= t[line - 8] <= 0.5
    assert str(info.value) == (
        f"f.csv:{line}: speed 12 m/s (median over the 0.5 s from t = {t[line - 8]:.3f} s) "
        f"is above ingest.max_speed_m_s = 10 m/s, more than a human arm does; {HINT_UNIT}")


def test_exactly_half_a_window_above_the_limit_is_not_sustained() -> None:
    t = np.arange(100) / 100.0
    v = np.zeros(100)
    v[:50] = 20.0
    assert sustained_excess(t, v, 10.0, 1.0) is None  # one whole window, 50 of 100 above
    v[50] = 20.0
    assert sustained_excess(t, v, 10.0, 1.0) == (0, 20.0)


def test_a_recording_shorter_than_a_window_is_one_window() -> None:
    t = np.arange(12) / 120.0
    assert sustained_excess(t, np.full(12, 11.0), 10.0, 0.5) == (0, 11.0)
    assert sustained_excess(t, np.r_[np.full(6, 11.0), np.zeros(6)], 10.0, 0.5) is None


def test_the_last_few_samples_alone_are_no_window() -> None:
    """A glitch in the final frames must not become the median of a truncated window."""
    t = np.arange(240) / 120.0
    v = np.zeros(240)
    v[-3:] = 50.0
    assert sustained_excess(t, v, 10.0, 0.5) is None


def test_gaps_widen_the_baseline_and_are_not_speed() -> None:
    t = np.arange(240) / 120.0
    x = np.linspace(0.0, 0.3, 240)
    pos = np.stack([x, np.zeros_like(x), np.ones_like(x)], axis=1)
    pos[100:125] = np.nan  # 0.2 s untracked
    m = motion_over_baseline(_line_samples(t, pos), 0.05)
    assert not np.isin(m.index, np.arange(100, 125)).any()
    assert np.allclose(m.speed, 0.3 / (239 / 120.0))  # constant speed, across the gap too
    assert np.nanmax(m.accel) < 1e-9


def _reach(rate: float, duration: float, distance: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(int(rate * (duration + 1.0))) / rate
    tau = np.clip((t - 0.5) / duration, 0.0, 1.0)
    g = 10 * tau**3 - 15 * tau**4 + 6 * tau**5  # minimum jerk
    pos = np.stack([0.4 + distance * g, -0.2 + 0.3 * distance * g, 1.0 + 0.05 * np.sin(np.pi * g)], axis=1)
    return t, pos


@settings(max_examples=60, deadline=None)
@given(
    rate=st.sampled_from([60.0, 100.0, 120.0, 240.0, 360.0]),
    duration=st.floats(0.3, 2.5),
    distance=st.floats(0.05, 0.45),
    glitches=st.lists(st.tuples(st.floats(0.0, 1.0), st.floats(-0.5, 0.5), st.integers(1, 2)), max_size=3),
    frozen=st.one_of(st.none(), st.tuples(st.floats(0.0, 0.9), st.floats(0.05, 0.9))),
    noise=st.floats(0.0, 0.0005),
    seed=st.integers(0, 2**16),
)
def test_glitches_frozen_markers_and_noise_never_make_a_human_reach_implausible(
    rate: float, duration: float, distance: float, glitches: list, frozen, noise: float, seed: int
) -> None:
    """Up to three marker glitches of up to 50 cm, lasting one or two frames, a frozen marker of up to
    0.9 s that then jumps back, and capture noise, at 60 to 360 Hz: never a rejection."""
    t, pos = _reach(rate, duration, distance)
    rng = np.random.default_rng(seed)
    pos = pos + rng.normal(0.0, noise, pos.shape)
    n = t.size
    if frozen is not None:
        a = int(frozen[0] * (n - 2))
        b = min(n, a + max(2, int(frozen[1] * rate)))
        pos[a:b] = pos[a]
    for where, jump, frames in glitches:
        i = int(where * (n - frames))
        pos[i:i + frames, 0] += jump
    check_plausible(_line_samples(t, pos), "reach.csv", LIMITS)


@settings(max_examples=60, deadline=None)
@given(rate=st.sampled_from([60.0, 120.0, 360.0, 1200.0]), period_baselines=st.floats(4.0, 40.0),
       ratio=st.one_of(st.floats(0.05, 0.6), st.floats(2.5, 20.0)))
def test_a_smooth_motion_is_judged_by_its_true_acceleration(rate: float, period_baselines: float,
                                                           ratio: float) -> None:
    """Back and forth, ``a(t) = a0 cos(w t)``, whose median |a| is ``ratio`` times the limit, for two windows:
    rejected when well above the limit, accepted when well below, at any frame rate (a misstated frame
    rate makes a human motion exactly such a fast one). The estimator holds for motions slower than
    the baseline (a period of 4 baselines or more); the second difference over it loses at most 19 %.
    """
    period = period_baselines * LIMITS.baseline_s
    w = 2 * np.pi / period
    a0 = ratio * LIMITS.max_accel_m_s2 / np.cos(np.pi / 4)  # median |cos| = cos(pi / 4)
    amplitude = 2 * a0 / w**2
    assume(amplitude < 10.0 and a0 / w < 0.8 * LIMITS.max_speed_m_s)  # the speed stays below its limit
    t = np.arange(int(rate * max(2 * period, 2 * LIMITS.window_s))) / rate
    g = 0.5 - 0.5 * np.cos(w * t)
    pos = np.stack([amplitude * (g - 0.5), np.zeros_like(g), np.ones_like(g)], axis=1)
    if ratio < 1:
        check_plausible(_line_samples(t, pos), "take.csv", LIMITS)
    else:
        with pytest.raises(LogFormatError, match=r"^take\.csv:\d+: acceleration \S+ m/s\^2 \(median over the "
                                                 r"0\.5 s from t = \S+ s\) is above ingest\.max_accel_m_s2 = 50"):
            check_plausible(_line_samples(t, pos), "take.csv", LIMITS)
