"""Legacy per-trial CSV reader: t,x,y,z and frame,x,y,z layouts, told apart by content; bad input."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carefulness.io import LogFormatError, read_trial, sniff_format
from carefulness.trial import TrialId

ID = TrialId("p04", "blue-cup", "empty", "3_right")


def write(tmp_path: Path, text: str, name: str = "3_right.csv") -> Path:
    p = tmp_path / name
    p.write_bytes(text.encode("utf-8"))
    return p


def time_rows(n: int = 60, rate: float = 120.0, t0: float = 0.0) -> list[str]:
    return [f"{t0 + k / rate:.6f},{0.5 + 0.001 * k:.6f},{-0.2:.6f},{0.9 - 0.002 * k:.6f}" for k in range(n)]


def frame_rows(n: int = 60, blank_every: int = 0, f0: int = 100) -> list[str]:
    out = []
    for k in range(n):
        if blank_every and k % blank_every == 0 and 0 < k < n - 1:
            out.append(f"{f0 + k},,,")
        else:
            out.append(f"{f0 + k},{0.5 + 0.001 * k:.6f},-0.2,0.9")
    return out


def read(path: Path, **kw) -> object:
    return read_trial(path, body="wrist", identity=ID, **kw)


def expect_error(path: Path, line: int | None, *words: str, **kw) -> LogFormatError:
    with pytest.raises(LogFormatError) as info:
        read(path, **kw)
    assert info.value.line == line and info.value.path == str(path)
    assert str(info.value).startswith(f"{path}:{line}: " if line else f"{path}: ")
    for w in words:
        assert w in info.value.reason, info.value.reason
    return info.value


def test_time_layout(tmp_path: Path) -> None:
    p = write(tmp_path, "\n".join(time_rows(60, t0=3.0)) + "\n")
    tr = read(p)
    assert sniff_format(p) == "legacy-csv" and tr.source_format == "legacy-csv"
    assert tr.meta["layout"] == "t,x,y,z" and tr.rate_hz == 120.0 and tr.orientation is None
    assert tr.t[0] == 3.0 and tr.body == "wrist" and tr.length_unit == "m"
    np.testing.assert_allclose(tr.position[1], [0.501, -0.2, 0.898])
    np.testing.assert_array_equal(tr.frame, np.arange(60))


def test_time_layout_rate_given(tmp_path: Path) -> None:
    tr = read(write(tmp_path, "\n".join(time_rows(60, rate=100.0))), rate_hz=100.0)
    assert tr.rate_hz == 100.0 and tr.meta["rate_source"] == "given"


def test_frame_layout_read_as_capture_frames(tmp_path: Path) -> None:
    tr = read(write(tmp_path, "\r\n".join(frame_rows(60, blank_every=7)) + "\r\n"), legacy_frame_column="capture")
    assert tr.meta["layout"] == "frame,x,y,z" and tr.rate_hz == 120.0 and tr.meta["rate_source"] == "default"
    assert tr.meta["clock"] == "frame column read as capture frames at 120 Hz (t = frame / rate)"
    assert tr.frame[0] == 100 and tr.t[0] == pytest.approx(100 / 120.0)
    assert np.isnan(tr.position[7]).all() and (~tr.valid).sum() == 8
    np.testing.assert_allclose(np.diff(tr.t), 1 / 120.0)


def test_frame_layout_rate_from_config(tmp_path: Path) -> None:
    for reading in ("ticks", "capture"):
        tr = read(write(tmp_path, "\n".join(frame_rows(60))), rate_hz=240.0, legacy_frame_column=reading)
        assert tr.rate_hz == 240.0 and tr.t[1] - tr.t[0] == pytest.approx(1 / 240.0)


def logger_file(rng: np.random.Generator, n_tracked: int, speed: float = 0.4) -> tuple[str, np.ndarray]:
    """A frame,x,y,z file as the paper's logger wrote them: one row per logger tick, about one in ten
    carrying a position, irregular tick gaps (1 to 71), consecutive tracked rows one 120 Hz frame apart.

    Returns the text and the true positions of the tracked rows [m] (a reach at ``speed`` m/s along x
    with a vertical arc).
    """
    k = np.arange(n_tracked)
    s = k / (n_tracked - 1)
    pos = np.column_stack([0.3 + speed * k / 120.0, -0.1 + 0.0 * k, 1.0 + 0.05 * np.sin(np.pi * s)])
    gaps = np.clip(rng.geometric(0.1, size=n_tracked), 1, 71)
    ticks = 3 + np.cumsum(gaps)
    rows, tracked = [], dict(zip(ticks.tolist(), pos))
    for tick in range(int(ticks[-1]) + rng.integers(5, 40)):
        p = tracked.get(tick)
        rows.append(f"{tick},,," if p is None else f"{tick},{p[0]:.6f},{p[1]:.6f},{p[2]:.6f}")
    return "\n".join(rows) + "\n", pos


@given(seed=st.integers(0, 2**32 - 1), n_tracked=st.integers(80, 437), speed=st.floats(0.1, 1.2))
@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
def test_logger_ticks_files_are_whole_trials_with_the_right_speeds(tmp_path: Path, seed: int, n_tracked: int,
                                                                  speed: float) -> None:
    """The real frame,x,y,z layout: every such file is one complete 120 Hz trial, at its true speed."""
    text, truth = logger_file(np.random.default_rng(seed), n_tracked, speed)
    rows = text.splitlines()
    share = n_tracked / len(rows)
    assert 0.05 < share < 0.2  # about one tracked row in ten, like the real files
    tr = read(write(tmp_path, text, f"{seed}.csv"))
    assert tr.n_samples == n_tracked and tr.valid.all()  # complete: no gap, nothing untracked
    np.testing.assert_allclose(tr.position, truth, atol=1e-6)
    np.testing.assert_allclose(np.diff(tr.t), 1 / 120.0, rtol=1e-12)
    v = np.linalg.norm(np.diff(tr.position, axis=0), axis=1) * 120.0  # speed as read [m/s]
    np.testing.assert_allclose(v, np.linalg.norm(np.diff(truth, axis=0), axis=1) * 120.0, rtol=1e-3, atol=1e-3)
    assert np.median(v) >= speed  # at least the horizontal speed: never a slow motion
    assert tr.meta["clock"].startswith(f"inferred: the {n_tracked} tracked rows (of {len(rows)}) read as "
                                       "consecutive 120 Hz samples")
    # Read as capture frames, the same file is a slow motion full of gaps (what rejected every such
    # real file before, as "gap longer than max_gap_s").
    slow = read(write(tmp_path, text, f"{seed}.csv"), legacy_frame_column="capture", max_gap_s=10.0)
    assert slow.t[-1] - slow.t[0] > 5 * (tr.t[-1] - tr.t[0])
    assert (~slow.valid).sum() > 4 * n_tracked


def test_frame_layout_with_no_position_at_all(tmp_path: Path) -> None:
    expect_error(write(tmp_path, "\n".join(f"{k},,," for k in range(30))), None, "no row of its 30 carries a position")


def test_unknown_frame_column_reading(tmp_path: Path) -> None:
    expect_error(write(tmp_path, "\n".join(frame_rows(60))), None, "frame_column 'seconds' is not one of ticks, capture",
                 legacy_frame_column="seconds")


def test_semicolons_and_blanks(tmp_path: Path) -> None:
    rows = [r.replace(",", " ; ") for r in time_rows(40)]
    tr = read(write(tmp_path, "\n".join(rows), "x.txt"))
    assert tr.n_samples == 40 and tr.valid.all()


def test_truncated_last_line(tmp_path: Path) -> None:
    rows = time_rows(60)
    rows[-1] = rows[-1][:12]
    expect_error(write(tmp_path, "\n".join(rows)), 60, "last line is truncated: 2 of 4 fields")


def test_non_numeric(tmp_path: Path) -> None:
    rows = time_rows(60)
    rows[9] = rows[9].replace("-0.200000", "-0.2O0000")
    expect_error(write(tmp_path, "\n".join(rows)), 10, "non-numeric field '-0.2O0000' in column 3 (y)")


def test_literal_nan(tmp_path: Path) -> None:
    rows = frame_rows(60)
    rows[5] = "105,nan,nan,nan"
    expect_error(write(tmp_path, "\n".join(rows)), 6, "literal 'nan' in column 2 (x)", "empty fields")


def test_empty_time_field(tmp_path: Path) -> None:
    rows = time_rows(60)
    rows[5] = ",1,2,3"
    expect_error(write(tmp_path, "\n".join(rows)), 6, "first field (time or frame) is empty")


def test_duplicated_time(tmp_path: Path) -> None:
    rows = time_rows(60)
    rows[20] = rows[19]
    expect_error(write(tmp_path, "\n".join(rows)), 21, "duplicated time stamp 0.158333 s", "same as on line 20")


def test_gap_in_time_rows(tmp_path: Path) -> None:
    rows = time_rows(120)
    del rows[40:80]  # 40 samples missing: 0.333 s
    expect_error(write(tmp_path, "\n".join(rows)), 41, "gap of 0.333 s", "max_gap_s = 0.25")


def test_too_few_samples(tmp_path: Path) -> None:
    expect_error(write(tmp_path, time_rows(1)[0] + "\n"), None, "too few tracked samples of 'wrist': 1 of 1")


def test_blank_line_inside(tmp_path: Path) -> None:
    rows = time_rows(60)
    rows[30] = ""
    expect_error(write(tmp_path, "\n".join(rows)), 31, "blank line inside the data rows")
