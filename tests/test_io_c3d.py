"""C3D reader: files written with ezc3d in a tmp folder; units, residuals, labels, malformed files."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from carefulness.io import LogFormatError, read_trial, sniff_format
from carefulness.trial import TrialId

ID = TrialId("p05", "glass", "full", "trial03")
N = 60


def write_c3d(path: Path, *, units: str | None = "mm", labels: tuple[str, ...] = ("wrist", "cup"),
              rate: float = 120.0, scale: float = 1000.0) -> np.ndarray:
    """Write a small C3D; return the points [m] of marker 0, shape (N, 3)."""
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = [rate]
    c["parameters"]["POINT"]["LABELS"]["value"] = labels
    if units is not None:
        c.add_parameter("POINT", "UNITS", [units])
    t = np.arange(N) / rate
    pts = np.ones((4, len(labels), N))
    for m in range(len(labels)):
        pts[0, m] = 0.3 + 0.1 * np.sin(t + m)
        pts[1, m] = -0.2 + 0.05 * t
        pts[2, m] = 0.9 + 0.01 * m
    pts[:3] *= scale
    pts[:3, 0, 10] = 0.0  # untracked: all zeros
    c["data"]["points"] = pts
    res = np.zeros((1, len(labels), N))
    res[0, 0, 20] = -1.0  # untracked: negative residual
    c["data"]["meta_points"]["residuals"] = res
    c.write(str(path))
    return pts[:3, 0].T / scale


def read(path: Path, body: str = "wrist") -> object:
    return read_trial(path, body=body, identity=ID)


def test_read_mm(tmp_path: Path) -> None:
    p = tmp_path / "trial03.c3d"
    want = write_c3d(p)
    tr = read(p)
    assert sniff_format(p) == "c3d" and tr.source_format == "c3d" and tr.length_unit == "mm"
    assert tr.rate_hz == 120.0 and tr.n_samples == N and tr.orientation is None
    assert np.isnan(tr.position[10]).all() and np.isnan(tr.position[20]).all() and tr.valid.sum() == N - 2
    ok = tr.valid
    np.testing.assert_allclose(tr.position[ok], want[ok], atol=1e-6)
    np.testing.assert_allclose(tr.t[1], 1 / 120.0)


def test_units_metres_and_default(tmp_path: Path) -> None:
    write_c3d(tmp_path / "m.c3d", units="m", scale=1.0)
    write_c3d(tmp_path / "mm.c3d", units="mm")
    write_c3d(tmp_path / "none.c3d", units=None)
    m, mm, default = (read(tmp_path / f) for f in ("m.c3d", "mm.c3d", "none.c3d"))
    assert m.length_unit == "m" and default.meta["point_units"] == "mm"
    np.testing.assert_allclose(m.position, mm.position, atol=1e-6, equal_nan=True)
    np.testing.assert_allclose(default.position, mm.position, equal_nan=True)


def test_second_marker(tmp_path: Path) -> None:
    write_c3d(tmp_path / "a.c3d")
    tr = read(tmp_path / "a.c3d", "cup")
    assert tr.valid.all() and tr.body == "cup"


def test_missing_marker_lists_labels(tmp_path: Path) -> None:
    p = tmp_path / "a.c3d"
    write_c3d(p)
    with pytest.raises(LogFormatError) as info:
        read(p, "elbow")
    assert str(info.value) == f"{p}: no marker labelled 'elbow' (markers: 'wrist', 'cup')"


def test_unknown_unit(tmp_path: Path) -> None:
    p = tmp_path / "a.c3d"
    write_c3d(p, units="in")
    with pytest.raises(LogFormatError, match=r"a\.c3d: unknown POINT:UNITS 'in' \(expected mm, cm or m\)"):
        read(p)


def test_truncated(tmp_path: Path) -> None:
    p = tmp_path / "a.c3d"
    write_c3d(p)
    data = p.read_bytes()
    cut = tmp_path / "cut.c3d"
    cut.write_bytes(data[:-400])  # the last 128 bytes are block padding
    with pytest.raises(LogFormatError, match=r"cut\.c3d: C3D file is truncated: its header describes \d+ bytes"):
        read(cut)
    cut.write_bytes(data[:300])
    with pytest.raises(LogFormatError, match=r"too short for a C3D file \(300 bytes"):
        read(cut)


_FUZZ = r"""
import json, random, sys
from pathlib import Path
from carefulness.io import LogFormatError, read_trial
from carefulness.trial import TrialId
src, out = Path(sys.argv[1]).read_bytes(), Path(sys.argv[2])
rng = random.Random(int(sys.argv[3]))
counts = {"ok": 0, "LogFormatError": 0}
for k in range(int(sys.argv[4])):
    b = bytearray(src)
    if k % 3 == 0:
        b = b[: rng.randrange(len(b))]
    else:
        lo, hi = (512, 1024 * 2) if k % 3 == 1 else (0, len(b))
        for _ in range(rng.randint(1, 6)):
            b[rng.randrange(lo, min(hi, len(b)))] = rng.randrange(256)
    out.write_bytes(bytes(b))
    try:
        read_trial(out, body="wrist", identity=TrialId("p", "o", "c", "t"))
        counts["ok"] += 1
    except LogFormatError:
        counts["LogFormatError"] += 1
print(json.dumps(counts))
"""


def test_mutated_files_only_raise_log_format_error(tmp_path: Path) -> None:
    """Truncated and byte-mutated C3D files never crash the interpreter or raise another exception.

    Runs in a subprocess so that a crash inside ezc3d shows as a failure, not a dead test run.
    """
    p = tmp_path / "a.c3d"
    write_c3d(p)
    proc = subprocess.run([sys.executable, "-c", _FUZZ, str(p), str(tmp_path / "m.c3d"), "7", "150"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
    counts = json.loads(proc.stdout)
    assert counts["ok"] + counts["LogFormatError"] == 150 and counts["LogFormatError"] > 0
