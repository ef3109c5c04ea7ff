"""Tests of carefulness.io.mcap: Trial <-> MCAP, lossless, deterministic, readable by Rerun."""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import polars as pl
import pytest
from foxglove_schemas_protobuf.PoseInFrame_pb2 import PoseInFrame
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp
from mcap.reader import make_reader

from carefulness.errors import CarefulnessError, McapFormatError
from carefulness.io import mcap
from carefulness.trial import Trial, TrialId

MOTIVE_FIXTURE = Path(__file__).resolve().parent / "fixtures" / "motive" / "take_format_1.21_meters.csv"


def make_trial(n: int = 200, orientation: bool = True, raw: bytes | None = None, seed: int = 0) -> Trial:
    """A 120 Hz trial with an untracked gap (NaN rows) and a non-ASCII header fact."""
    rng = np.random.default_rng(seed)
    t = 0.25 + np.arange(n) / 120.0
    position = rng.normal(scale=0.3, size=(n, 3))
    position[n // 4 : n // 4 + 7] = np.nan
    quat = None
    if orientation:
        quat = rng.normal(size=(n, 4))
        quat /= np.linalg.norm(quat, axis=1, keepdims=True)
        quat[n // 4 : n // 4 + 7] = np.nan
    return Trial(
        id=TrialId("p03", "red_cup", "full", "7"),
        label="careful",
        t=t,
        position=position,
        orientation=quat,
        frame=np.arange(n) + 30,
        rate_hz=120.0,
        body="Rigid Body 1" if orientation else "RWrist",
        source_format="motive-csv" if orientation else "legacy-csv",
        source_path="logs/p03/red_cup/full/7.csv",
        source_sha256=hashlib.sha256(raw).hexdigest() if raw is not None else "",
        length_unit="mm",
        task="handover",
        synthetic=False,
        meta={"take_name": "Prise n°7 — ümlaut", "export": "1.21"},
    )


RAW_CSV = "Format Version,1.21,Take Name,Prise n°7\r\n\r\nFrame,Time (Seconds),X,Y,Z\r\n0,0.0,1,,3\r\n".encode()


def rerun_exe() -> Path:
    """The rerun CLI of this venv (shipped with rerun-sdk)."""
    beside = Path(sys.executable).parent / "rerun"
    if beside.exists():
        return beside
    found = shutil.which("rerun")
    if found is None:
        pytest.skip("rerun CLI not found")
    return Path(found)


# --- round trip -------------------------------------------------------------------------------


@pytest.mark.parametrize("orientation", [True, False])
def test_round_trip_bit_exact(tmp_path: Path, orientation: bool) -> None:
    trial = make_trial(orientation=orientation, raw=RAW_CSV)
    path = tmp_path / "a" / "b.mcap"
    mcap.write_trial(trial, path, raw=RAW_CSV)
    back = mcap.read_trial(path)
    assert back == trial
    assert not back.valid.all() and np.isnan(back.position).any()
    if orientation:
        assert back.orientation is not None
    else:
        assert back.orientation is None
    assert [p.name for p in path.parent.iterdir()] == ["b.mcap"]  # no temporary left


def test_nan_payload_and_signed_zero_survive(tmp_path: Path) -> None:
    trial = make_trial(n=5)
    odd_nan = np.frombuffer(np.uint64(0x7FF8_DEAD_BEEF_0001).tobytes(), dtype=np.float64)[0]
    trial.position[0] = [odd_nan, -0.0, np.inf]
    trial.orientation[1] = [-np.nan, 0.0, -0.0, -np.inf]  # type: ignore[index]
    mcap.write_trial(trial, tmp_path / "x.mcap")
    assert mcap.read_trial(tmp_path / "x.mcap") == trial


def test_empty_trial(tmp_path: Path) -> None:
    trial = make_trial(n=0, orientation=False)
    mcap.write_trial(trial, tmp_path / "e.mcap")
    assert mcap.read_trial(tmp_path / "e.mcap") == trial


_text = st.text(max_size=12)
_any_f8 = st.floats(allow_nan=True, allow_infinity=True, width=64)


@st.composite
def trials(draw: st.DrawFn) -> Trial:
    n = draw(st.integers(0, 40))
    t = draw(hnp.arrays(np.float64, n, elements=st.floats(0.0, 1e6, allow_nan=False)))
    if draw(st.booleans()):
        t = np.sort(t)
    quat = draw(st.one_of(st.none(), hnp.arrays(np.float64, (n, 4), elements=_any_f8)))
    return Trial(
        id=TrialId(draw(_text), draw(_text), draw(st.sampled_from(["empty", "full", "half", ""])), draw(_text)),
        t=t,
        position=draw(hnp.arrays(np.float64, (n, 3), elements=_any_f8)),
        orientation=quat,
        frame=draw(hnp.arrays(np.int64, n)),
        rate_hz=draw(st.floats(allow_nan=False)),
        body=draw(_text),
        source_format=draw(_text),
        source_path=draw(_text),
        source_sha256=draw(st.sampled_from(["", "ab" * 32])),
        length_unit=draw(st.sampled_from(["m", "mm", "cm"])),
        task=draw(st.sampled_from(["", "handover", "pick-place"])),
        synthetic=draw(st.booleans()),
        meta=draw(st.dictionaries(_text, _text, max_size=4)),
    )


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(trial=trials(), raw=st.one_of(st.none(), st.binary(max_size=64)))
def test_round_trip_hypothesis(trial: Trial, raw: bytes | None) -> None:
    if raw is not None and trial.source_sha256:
        trial = trial.with_(source_sha256=hashlib.sha256(raw).hexdigest())
    with tempfile.TemporaryDirectory() as d:
        path = Path(d) / "h.mcap"
        mcap.write_trial(trial, path, raw=raw, raw_name="src.bin" if raw is not None else None)
        assert mcap.read_trial(path) == trial
        assert mcap.read_metadata(path) == trial.metadata()
        if raw is not None:
            assert mcap.read_attachment(path) == ("src.bin", raw)
        with open(path, "rb") as f:  # messages in time order, one per sample
            times = [m.log_time for _, _, m in make_reader(f).iter_messages(topics=[mcap.POSE_TOPIC],
                                                                           log_time_order=False)]
        assert times == sorted(times) and len(times) == trial.n_samples


# --- attachments and metadata --------------------------------------------------------------------


def _attachments(path: Path) -> dict[str, tuple[str, bytes, int, int]]:
    with open(path, "rb") as f:
        return {
            a.name: (a.media_type, bytes(a.data), a.log_time, a.create_time) for a in make_reader(f).iter_attachments()
        }


def test_attachment_is_source_bytes(tmp_path: Path) -> None:
    raw = MOTIVE_FIXTURE.read_bytes() if MOTIVE_FIXTURE.exists() else RAW_CSV
    trial = make_trial(raw=raw).with_(source_path="logs/p03/red_cup/full/take_format_1.21_meters.csv")
    path = tmp_path / "t.mcap"
    mcap.write_trial(trial, path, raw=raw)
    name, data = mcap.read_attachment(path)
    assert name == "take_format_1.21_meters.csv" and data == raw
    att = _attachments(path)
    assert att[name][0] == "text/csv"
    assert att[name][2] == att[name][3] == round(trial.t[0] * 1e9) + mcap.DEFAULT_EPOCH_NS
    assert att[mcap.SAMPLES_ATTACHMENT][0] == "application/octet-stream"


def test_c3d_attachment_media_type(tmp_path: Path) -> None:
    raw = bytes(range(256)) * 3
    trial = make_trial(raw=raw).with_(source_path="logs/p03/red_cup/full/7.c3d", source_format="c3d")
    mcap.write_trial(trial, tmp_path / "c.mcap", raw=raw)
    assert mcap.read_attachment(tmp_path / "c.mcap") == ("7.c3d", raw)
    assert _attachments(tmp_path / "c.mcap")["7.c3d"][0] == "application/octet-stream"


def test_no_raw_and_bad_raw(tmp_path: Path) -> None:
    trial = make_trial(raw=RAW_CSV)
    mcap.write_trial(trial, tmp_path / "n.mcap")
    with pytest.raises(LookupError):
        mcap.read_attachment(tmp_path / "n.mcap")
    assert mcap.read_format(tmp_path / "n.mcap")["raw_attachment"] == ""
    with pytest.raises(ValueError, match="sha256"):
        mcap.write_trial(trial, tmp_path / "bad.mcap", raw=RAW_CSV + b"x")
    with pytest.raises(ValueError, match="reserved"):
        mcap.write_trial(trial, tmp_path / "bad.mcap", raw=RAW_CSV, raw_name=mcap.SAMPLES_ATTACHMENT)
    assert not (tmp_path / "bad.mcap").exists()


def test_metadata_content(tmp_path: Path) -> None:
    trial = make_trial(orientation=False, raw=RAW_CSV)
    path = tmp_path / "m.mcap"
    mcap.write_trial(trial, path, raw=RAW_CSV)
    meta = mcap.read_metadata(path)
    assert meta == trial.metadata()
    assert meta["participant"] == "p03" and meta["label"] == "careful" and meta["orientation"] == "none"
    assert meta["rate_hz"] == "120.0" and meta["length_unit"] == "m" and meta["length_unit_source"] == "mm"
    assert meta["source_sha256"] == hashlib.sha256(RAW_CSV).hexdigest()
    assert meta["meta.take_name"] == "Prise n°7 — ümlaut" and meta["n_samples"] == "200"
    fmt = mcap.read_format(path)
    assert fmt["format"] == "carefulness.mcaplog" and fmt["format_version"] == "2"
    assert fmt["time_epoch_ns"] == str(mcap.DEFAULT_EPOCH_NS) and fmt["recording_name"] == "p03/red_cup/full/7"
    assert fmt["pose_topic"] == "/mocap/pose" and fmt["raw_attachment"] == "7.csv"
    assert fmt["raw_media_type"] == "text/csv" and fmt["samples_attachment"] == "carefulness.samples"


# --- file structure, determinism ----------------------------------------------------------------


@pytest.mark.parametrize("orientation", [True, False])
def test_valid_mcap_pose_channel(tmp_path: Path, orientation: bool) -> None:
    trial = make_trial(orientation=orientation)
    path = tmp_path / "v.mcap"
    mcap.write_trial(trial, path)
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None and summary.statistics is not None
        tracked = int(np.isfinite(trial.position).all(axis=1).sum())
        assert summary.statistics.message_count == trial.n_samples + 2 * tracked + 1
        assert summary.chunk_indexes and all(c.compression in ("zstd", "lz4") for c in summary.chunk_indexes)
        assert {c.topic for c in summary.channels.values()} == {"/mocap/pose", "/tf", "/mocap/point", "/mocap/path"}
        assert sorted(s.name for s in summary.schemas.values()) == [
            "foxglove.FrameTransform", "foxglove.PointCloud", "foxglove.PoseInFrame"]
        assert reader.get_header().library.startswith("carefulness.mcaplog/2 ")
        msgs = list(reader.iter_messages(topics=["/mocap/pose"], log_time_order=False))
    assert len(msgs) == trial.n_samples
    ns = np.rint(trial.t * 1e9).astype(np.int64) + mcap.epoch_ns(trial)
    for i, (_, channel, m) in enumerate(msgs):
        pose = PoseInFrame.FromString(m.data)
        assert m.log_time == m.publish_time == ns[i] == pose.timestamp.ToNanoseconds()
        assert pose.frame_id == "mocap" and channel.message_encoding == "protobuf"
        q = pose.pose.orientation
        want_q = trial.orientation[i] if trial.orientation is not None else [0.0, 0.0, 0.0, 1.0]
        np.testing.assert_array_equal([q.x, q.y, q.z, q.w], want_q)
        p = pose.pose.position
        np.testing.assert_array_equal([p.x, p.y, p.z], trial.position[i])


def test_deterministic(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trial = make_trial(raw=RAW_CSV)
    mcap.write_trial(trial, tmp_path / "1.mcap", raw=RAW_CSV)
    monkeypatch.setattr(time, "time", lambda: 2.0e9)
    monkeypatch.setattr(time, "time_ns", lambda: 2 * 10**18)
    mcap.write_trial(make_trial(raw=RAW_CSV), tmp_path / "sub" / "2.mcap", raw=RAW_CSV)
    assert (tmp_path / "1.mcap").read_bytes() == (tmp_path / "sub" / "2.mcap").read_bytes()


def test_inconsistent_pose_channel_detected(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trial = make_trial(n=20)
    other = trial.with_(position=trial.position + 1e-12)
    real = mcap._samples_bytes
    monkeypatch.setattr(mcap, "_samples_bytes", lambda tr: real(other))
    mcap.write_trial(trial, tmp_path / "i.mcap")
    with pytest.raises(McapFormatError, match="disagrees"):
        mcap.read_trial(tmp_path / "i.mcap")
    assert mcap.read_trial(tmp_path / "i.mcap", verify=False) == other


def test_inconsistent_metadata_detected(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    trial = make_trial(n=20)
    real = Trial.metadata
    with monkeypatch.context() as m:  # a file claiming millimetres, though samples are always stored in metres
        m.setattr(Trial, "metadata", lambda self: {**real(self), "length_unit": "mm"})
        mcap.write_trial(trial, tmp_path / "l.mcap")
    with pytest.raises(McapFormatError, match=r"metadata inconsistent in \['length_unit'\]"):
        mcap.read_trial(tmp_path / "l.mcap")
    with monkeypatch.context() as m:  # a label that is neither careful nor not careful
        m.setattr(Trial, "metadata", lambda self: {**real(self), "label": "sloppy"})
        mcap.write_trial(trial, tmp_path / "s.mcap")
    with pytest.raises(McapFormatError, match="unknown label 'sloppy'"):
        mcap.read_trial(tmp_path / "s.mcap")


def test_failed_write_keeps_previous_file(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "k.mcap"
    path.write_bytes(b"previous")

    def boom(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk full")

    monkeypatch.setattr(mcap.Writer, "add_attachment", boom)
    with pytest.raises(RuntimeError):
        mcap.write_trial(make_trial(), path)
    assert path.read_bytes() == b"previous" and sorted(os.listdir(tmp_path)) == ["k.mcap"]


def test_negative_start_time_round_trips(tmp_path: Path) -> None:
    """A capture clock starting before 0 (legacy exports) is shifted in log_time only."""
    trial = make_trial(n=10)
    t = trial.t - trial.t[0] - 0.000195
    shifted = trial.with_(t=t)
    mcap.write_trial(shifted, tmp_path / "neg.mcap")
    assert mcap.read_trial(tmp_path / "neg.mcap") == shifted


def test_bad_times_rejected(tmp_path: Path) -> None:
    trial = make_trial(n=10)
    for bad in (1e10, np.nan, np.inf):
        t = trial.t.copy()
        t[3] = bad
        with pytest.raises(ValueError):
            mcap.write_trial(trial.with_(t=t), tmp_path / "b.mcap")


def test_foreign_mcap_rejected(tmp_path: Path) -> None:
    with pytest.raises(McapFormatError, match="not a carefulness.mcaplog file"):
        mcap.read_trial(_plain_mcap(tmp_path))


def _plain_mcap(tmp_path: Path) -> Path:
    """A valid MCAP that is not a carefulness trial log."""
    from mcap.writer import Writer

    path = tmp_path / "plain.mcap"
    with open(path, "wb") as f:
        w = Writer(f)
        w.start()
        w.finish()
    return path


# --- export -----------------------------------------------------------------------------------


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
@pytest.mark.parametrize("orientation", [True, False])
def test_export_samples(tmp_path: Path, suffix: str, orientation: bool) -> None:
    trial = make_trial(orientation=orientation)
    mcap.write_trial(trial, tmp_path / "s.mcap")
    out = tmp_path / "out" / f"s{suffix}"
    mcap.export_samples(tmp_path / "s.mcap", out)
    df = pl.read_csv(out) if suffix == ".csv" else pl.read_parquet(out)
    cols = ["t_s", "frame", "x_m", "y_m", "z_m"] + (["qx", "qy", "qz", "qw"] if orientation else [])
    assert df.columns == cols and df.height == trial.n_samples
    assert df["frame"].dtype == pl.Int64
    np.testing.assert_array_equal(df["t_s"].to_numpy(), trial.t)
    np.testing.assert_array_equal(df["frame"].to_numpy(), trial.frame)
    np.testing.assert_array_equal(df.select(["x_m", "y_m", "z_m"]).to_numpy(), trial.position)
    if orientation:
        np.testing.assert_array_equal(df.select(["qx", "qy", "qz", "qw"]).to_numpy(), trial.orientation)
    with pytest.raises(CarefulnessError, match=r"s\.json: the export must end in \.csv or \.parquet"):
        mcap.export_samples(tmp_path / "s.mcap", tmp_path / "s.json")


# --- Rerun ------------------------------------------------------------------------------------


def test_rerun_cli_reads_file(tmp_path: Path) -> None:
    """`rerun mcap convert` imports the file, `rerun rrd verify` accepts the result, the pose entity is there."""
    trial = make_trial(n=150, raw=RAW_CSV)
    src = tmp_path / "r.mcap"
    mcap.write_trial(trial, src, raw=RAW_CSV)
    home = tmp_path / "home"
    home.mkdir()
    env = {
        **os.environ,
        "HOME": str(home),
        "XDG_CONFIG_HOME": str(home / ".config"),
        "XDG_DATA_HOME": str(home / ".local/share"),
        "XDG_CACHE_HOME": str(home / ".cache"),
        "CI": "1",
        "NO_COLOR": "1",
    }
    exe = str(rerun_exe())

    def run(*args: str) -> subprocess.CompletedProcess[str]:
        res = subprocess.run([exe, *args], capture_output=True, text=True, env=env, timeout=120, check=False)
        assert res.returncode == 0, (args, res.stdout, res.stderr)
        return res

    check = run("mcap", "check", str(src))
    assert "/mocap/pose" in check.stdout and "ok" in check.stdout
    rrd = tmp_path / "r.rrd"
    conv = run("mcap", "convert", str(src), "-o", str(rrd))
    assert "/mocap/pose" in conv.stderr
    run("rrd", "verify", str(rrd))
    printed = run("rrd", "print", str(rrd)).stdout
    pose_chunks = [
        line for line in printed.splitlines() if "- /mocap/pose -" in line and "InstancePoses3D:translations" in line
    ]
    assert pose_chunks and f"with {trial.n_samples} rows" in pose_chunks[0]
    assert any("/__mcap_metadata" in line and "carefulness.trial" in line for line in printed.splitlines())
    # What the default view can show: the path and the moving point as Points3D, the body's frame as Transform3D.
    lines = printed.splitlines()
    assert any("- /mocap/point -" in line and "Points3D:positions" in line for line in lines)
    assert any("- /mocap/path -" in line and "Points3D:positions" in line for line in lines)
    assert any("- /tf -" in line and "Transform3D:child_frame" in line for line in lines)


def test_log_time_counts_from_the_capture_start(tmp_path: Path) -> None:
    """Motive's Capture Start Time (read as UTC), a ROS 2 bag's first stamp, else 2000-01-01 (documented)."""
    motive = make_trial(n=30).with_(meta={"capture_start_time": "2020-10-26 09.07.41.137 PM"})
    assert mcap.epoch_ns(motive) == 1603746461137000000  # 2020-10-26T21:07:41.137Z
    ros = make_trial(n=30).with_(meta={"capture_start_ns": "1700000000123456789"})
    assert mcap.epoch_ns(ros) == 1700000000123456789
    for meta in ({}, {"capture_start_time": "yesterday"}, {"capture_start_ns": "-5"}):
        assert mcap.epoch_ns(make_trial(n=30).with_(meta=meta)) == mcap.DEFAULT_EPOCH_NS == 946684800 * 10**9
    path = tmp_path / "m.mcap"
    mcap.write_trial(motive, path)
    assert mcap.read_trial(path) == motive
    with open(path, "rb") as f:
        first = next(iter(make_reader(f).iter_messages(topics=["/mocap/pose"])))[2]
    assert first.log_time == 1603746461137000000 + round(motive.t[0] * 1e9)


def test_viewer_channels(tmp_path: Path) -> None:
    """/tf per tracked sample (parent mocap, child the body), the point per tracked sample, the path once."""
    from foxglove_schemas_protobuf.FrameTransform_pb2 import FrameTransform
    from foxglove_schemas_protobuf.PointCloud_pb2 import PointCloud

    trial = make_trial(n=40)
    path = tmp_path / "v.mcap"
    mcap.write_trial(trial, path)
    tracked = np.isfinite(trial.position).all(axis=1)
    with open(path, "rb") as f:
        reader = make_reader(f)
        tf = [FrameTransform.FromString(m.data) for _, _, m in reader.iter_messages(topics=["/tf"])]
        pts = [PointCloud.FromString(m.data) for _, _, m in reader.iter_messages(topics=["/mocap/point"])]
        (whole,) = [PointCloud.FromString(m.data) for _, _, m in reader.iter_messages(topics=["/mocap/path"])]
    assert len(tf) == len(pts) == int(tracked.sum())
    assert {(m.parent_frame_id, m.child_frame_id) for m in tf} == {("mocap", "Rigid Body 1")}
    np.testing.assert_array_equal([[m.translation.x, m.translation.y, m.translation.z] for m in tf],
                                  trial.position[tracked])
    np.testing.assert_array_equal([[m.rotation.x, m.rotation.y, m.rotation.z, m.rotation.w] for m in tf],
                                  trial.orientation[tracked])
    xyz = np.frombuffer(whole.data, dtype="<f4").reshape(-1, 3)
    np.testing.assert_array_equal(xyz, trial.position[tracked].astype(np.float32))
    assert np.frombuffer(pts[3].data, dtype="<f4").tolist() == trial.position[tracked][3].astype(np.float32).tolist()


@pytest.mark.parametrize(
    ("content", "reason"),
    [
        (b"", "empty file (0 bytes), not an MCAP trial log"),
        (b"participant,trial\np01,1\n", "not an MCAP file (it starts with b'particip'"),
    ],
)
def test_not_an_mcap_file_is_named_with_its_reason(tmp_path: Path, content: bytes, reason: str) -> None:
    path = tmp_path / "bad.mcap"
    path.write_bytes(content)
    for read in (mcap.read_metadata, mcap.read_trial):
        with pytest.raises(McapFormatError) as info:
            read(path)
        assert str(info.value).startswith(f"{path}: {reason}")


def test_truncated_mcap_file_is_named_with_its_reason(tmp_path: Path) -> None:
    whole = tmp_path / "whole.mcap"
    mcap.write_trial(make_trial(n=50, raw=RAW_CSV), whole, raw=RAW_CSV)
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(whole.read_bytes()[:300])
    with pytest.raises(McapFormatError) as info:
        mcap.read_trial(cut)
    assert str(info.value).startswith(f"{cut}: truncated or corrupt MCAP file (")
    assert "rerun the ingest that wrote it" in str(info.value)
