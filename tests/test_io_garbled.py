"""Property: garbled input only ever raises LogFormatError, or gives a valid Trial."""

from __future__ import annotations

import atexit
import shutil
import tempfile
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from carefulness.bench.ingest import motive_csv
from carefulness.io import LogFormatError, read_trial
from carefulness.trial import Trial, TrialId

ID = TrialId("p01", "cup", "full", "1")
MOTIVE = motive_csv(40, rigid_bodies=("wrist",), markers_per_body=1, loose_markers=1, untracked_every=9)
LEGACY = "".join(f"{k / 120:.6f},{0.1 + k * 1e-3:.6f},0.2,{0.3 - k * 1e-3:.6f}\n" for k in range(40)).encode()
FRAMES = "".join(f"{k},{0.1 + k * 1e-3:.6f},0.2,0.3\n" if k % 7 else f"{k},,,\n" for k in range(40)).encode()
SETTINGS = settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow])
_TMP = Path(tempfile.mkdtemp(prefix="carefulness-garbled-"))
atexit.register(shutil.rmtree, _TMP, ignore_errors=True)


def check(data: bytes) -> None:
    """read_trial on ``data`` returns a valid Trial or raises LogFormatError naming the file."""
    path = _TMP / "garbled.csv"
    path.write_bytes(data)
    try:
        tr = read_trial(path, body="wrist", identity=ID, min_samples=5)
    except LogFormatError as err:
        assert str(err).startswith(str(path)) and err.reason
        assert err.line is None or err.line >= 1
        return
    assert isinstance(tr, Trial) and tr.n_samples >= 5
    assert np.all(np.diff(tr.t) > 0) and tr.valid.sum() >= 5
    assert not np.isinf(tr.position).any()


@st.composite
def mutated(draw: st.DrawFn, source: bytes) -> bytes:
    data = bytearray(source)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(["flip", "insert", "delete", "truncate"]))
        i = draw(st.integers(0, max(len(data) - 1, 0)))
        if op == "flip" and data:
            data[i] = draw(st.sampled_from(b",.-\r\n0e9 \"naif\x00\xff"))
        elif op == "insert":
            data[i:i] = draw(st.binary(min_size=1, max_size=8))
        elif op == "delete":
            del data[i:i + draw(st.integers(1, 40))]
        else:
            del data[i:]
    return bytes(data)


@SETTINGS
@given(st.binary(max_size=600))
def test_random_bytes(data: bytes) -> None:
    check(data)


@SETTINGS
@given(st.binary(min_size=1, max_size=600))
def test_random_bytes_after_a_motive_line(data: bytes) -> None:
    check(MOTIVE.split(b"\r\n", 1)[0] + b"\r\n" + data)


@SETTINGS
@given(mutated(MOTIVE))
def test_mutated_motive(data: bytes) -> None:
    check(data)


@SETTINGS
@given(mutated(LEGACY))
def test_mutated_legacy_time(data: bytes) -> None:
    check(data)


@SETTINGS
@given(mutated(FRAMES))
def test_mutated_legacy_frames(data: bytes) -> None:
    check(data)


@SETTINGS
@given(st.integers(0, len(MOTIVE)))
def test_truncated_motive(n: int) -> None:
    check(MOTIVE[:n])
