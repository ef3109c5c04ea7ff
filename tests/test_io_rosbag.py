"""Tests of carefulness.io.rosbag: ROS 2 bags written with rosbags' own writer, both storage formats, read as trials."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from rosbags.rosbag2 import Writer

from _rosbag import START_NS, STORAGES, STORE, T, motion, write_bag  # noqa: F401
from carefulness.errors import LogFormatError
from carefulness.io import mcap, read_trial, sniff_format
from carefulness.trial import TrialId

REPO = Path(__file__).resolve().parents[1]
IDENT = TrialId("r01", "red-cup", "full", "1")


@pytest.mark.parametrize("storage", ["mcap", "db3"])
@pytest.mark.parametrize("kind", ["pose", "transform", "tf"])
def test_bag_reads_as_a_trial(tmp_path: Path, storage: str, kind: str) -> None:
    src = write_bag(tmp_path / "bag", storage, kind)
    assert sniff_format(src) == f"rosbag2-{'mcap' if storage == 'mcap' else 'sqlite3'}"
    topic = None if kind == "tf" else "/mocap/wrist/pose"
    trial = read_trial(src, body="wrist", identity=IDENT, task="handover", ros_topic=topic)
    t, pos, quat = motion()
    np.testing.assert_allclose(trial.t, t, atol=1e-9)
    np.testing.assert_array_equal(trial.position, pos)
    np.testing.assert_array_equal(trial.orientation, quat)
    assert trial.rate_hz == pytest.approx(120.0, rel=1e-6) and trial.body == "wrist"
    assert trial.source_format == sniff_format(src) and trial.meta["capture_start_ns"] == str(START_NS)
    # The MCAP trial log counts its log times from the bag's first stamp.
    out = tmp_path / "trial.mcap"
    mcap.write_trial(trial, out, raw=src.read_bytes(), raw_name=src.name)
    assert mcap.read_trial(out) == trial and mcap.read_format(out)["time_epoch_ns"] == str(START_NS)


def test_storage_file_alone_without_metadata_yaml(tmp_path: Path) -> None:
    """A bag folder's storage file, renamed into the logs/ layout, is read by content."""
    src = write_bag(tmp_path / "bag", "mcap", "tf")
    alone = tmp_path / "logs" / "3.mcap"
    alone.parent.mkdir()
    shutil.copy(src, alone)
    assert read_trial(alone, body="wrist", identity=IDENT).n_samples == 120


@pytest.mark.parametrize("storage", ["mcap", "db3"])
def test_missing_topic_and_frame(tmp_path: Path, storage: str) -> None:
    src = write_bag(tmp_path / "bag", storage, "tf")
    with pytest.raises(LogFormatError) as info:
        read_trial(src, body="wrist", identity=IDENT, ros_topic="/optitrack/cup")
    assert str(info.value) == (f"{src}: no topic '/optitrack/cup' in the bag (the config's ros_topic); its topics: "
                               "/chatter (std_msgs/msg/String), /tf (tf2_msgs/msg/TFMessage)")
    with pytest.raises(LogFormatError, match=r"no transforms of /tf child frame 'cup' in the bag \(child frames "
                                             r"present: table, wrist\)"):
        read_trial(src, body="cup", identity=IDENT)
    with pytest.raises(LogFormatError, match="topic '/chatter' is std_msgs/msg/String, not one of"):
        read_trial(src, body="wrist", identity=IDENT, ros_topic="/chatter")
    pose = write_bag(tmp_path / "pose", storage, "pose")
    with pytest.raises(LogFormatError, match="no /tf topic"):
        read_trial(pose, body="wrist", identity=IDENT)


@pytest.mark.parametrize("storage", ["mcap", "db3"])
def test_empty_bag(tmp_path: Path, storage: str) -> None:
    with Writer(tmp_path / "bag", version=9, storage_plugin=STORAGES[storage]) as w:
        w.add_connection("/tf", "tf2_msgs/msg/TFMessage", typestore=STORE)
    (src,) = [p for p in (tmp_path / "bag").iterdir() if p.suffix in (".mcap", ".db3")]
    with pytest.raises(LogFormatError) as info:
        read_trial(src, body="wrist", identity=IDENT)
    assert str(info.value).startswith(f"{src}: no transforms of /tf child frame 'wrist' in the bag")


def test_too_few_samples_and_gaps_are_checked_like_any_reader(tmp_path: Path) -> None:
    src = write_bag(tmp_path / "short", "mcap", "pose", n=10)
    with pytest.raises(LogFormatError, match="too few tracked samples of 'wrist': 10 of 10 rows"):
        read_trial(src, body="wrist", identity=IDENT, ros_topic="/mocap/wrist/pose", min_samples=24)
    t, pos, quat = motion()
    keep = (t < 0.3) | (t > 0.7)  # a 0.4 s hole in the stream
    gap = write_bag(tmp_path / "gap", "db3", "pose", motion_=(t[keep], pos[keep], quat[keep]))
    with pytest.raises(LogFormatError, match="gap"):
        read_trial(gap, body="wrist", identity=IDENT, ros_topic="/mocap/wrist/pose", max_gap_s=0.25)


@pytest.mark.parametrize("storage", ["mcap", "db3"])
def test_truncated_bag(tmp_path: Path, storage: str) -> None:
    src = write_bag(tmp_path / "bag", storage, "tf")
    cut = tmp_path / f"cut.{storage}"
    cut.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    with pytest.raises(LogFormatError) as info:
        read_trial(cut, body="wrist", identity=IDENT)
    assert str(info.value).startswith(f"{cut}: ")
    assert "truncated or corrupt" in str(info.value)


def test_a_trial_log_in_logs_is_not_a_bag(tmp_path: Path) -> None:
    src = write_bag(tmp_path / "bag", "mcap", "tf")
    trial = read_trial(src, body="wrist", identity=IDENT)
    log = tmp_path / "log.mcap"
    mcap.write_trial(trial, log)
    with pytest.raises(LogFormatError, match="an MCAP file that is not a ROS 2 bag"):
        read_trial(log, body="wrist", identity=IDENT)


@pytest.fixture
def cfg() -> dict:
    from carefulness.config import load

    return load(REPO / "workflow" / "config.yaml")


def test_a_bag_participant_through_ingest_and_kinematics(tmp_path: Path, cfg: dict) -> None:
    """A small logs/ with a participant recorded as ROS 2 bags (both storages, /tf and a pose topic)."""
    from carefulness.pipeline.ingest import ingest_participant
    from carefulness.pipeline.kinematics import kinematics_participant

    logs = tmp_path / "logs"
    # The motion of a real (synthetic-cohort) Motive trial, replayed as bags.
    src = read_trial(REPO / "logs" / "p01" / "red-cup" / "full" / "1.csv", body="wrist", identity=IDENT)
    ok = np.isfinite(src.position).all(axis=1)
    rec = (src.t[ok] - src.t[ok][0], src.position[ok], src.orientation[ok])
    for cond, storage, trial in (("full", "mcap", "1"), ("empty", "db3", "2"), ("full", "db3", "3")):
        f = write_bag(tmp_path / "bags" / trial, storage, "tf", motion_=rec)
        (logs / "r01" / "red-cup" / cond).mkdir(parents=True, exist_ok=True)
        shutil.copy(f, logs / "r01" / "red-cup" / cond / f"{trial}{f.suffix}")
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\nr01\thandover\tno\tROS 2 bags\n")
    res = tmp_path / "results"
    rows = ingest_participant(logs, "r01", cfg, res / "mcap" / "r01", res / "ingest" / "r01.tsv")
    assert [(r.trial, r.status) for r in rows] == [("2", "accepted"), ("1", "accepted"), ("3", "accepted")]
    kin = kinematics_participant(res / "ingest" / "r01.tsv", cfg, res / "k.parquet", res / "s.parquet",
                                 res / "k.tsv")
    assert [r.status for r in kin] == ["accepted"] * 3
    steps = pl.read_parquet(res / "k.parquet")
    assert set(steps["trial"]) == {"1", "2", "3"} and steps.height > 100
    assert {"x", "xdot"} <= set(steps.columns)
