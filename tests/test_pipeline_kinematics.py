"""Tests of carefulness.pipeline.kinematics: the per-step and per-trial tables, and the stage over files."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import polars as pl
import pytest
import yaml

from _cohort import PARTICIPANTS, REPO, STILL, run_stages, truth_rejects, write_still
from _reaches import ONE, PARAMS, make_trial, recording
from carefulness.errors import StrictModeError
from carefulness.io.tables import polars_schema
from carefulness.io.layout import discover_trials
from carefulness.kinematics import process_trial
from carefulness.pipeline.ingest import ingest_participant
from carefulness.pipeline.kinematics import collect, kinematics_participant, summary_frame, trials_frame
from carefulness.pipeline.manifest import read_manifest
from carefulness.schema import SUMMARY, TRIALS
from carefulness.trial import Trial

TRIALS_SCHEMA = polars_schema(TRIALS)
SUMMARY_SCHEMA = polars_schema(SUMMARY)


def _cohort() -> list[tuple[Trial, object]]:
    out = []
    for k, (part, cond, trial) in enumerate([("p02", "empty", "1"), ("p01", "half", "10"), ("p01", "full", "2")]):
        tr, _, _ = recording([replace(ONE, T=0.8 + 0.2 * k)], 3.5, seed=k)
        tr = make_trial(tr.t, tr.position, participant=part, condition=cond, trial=trial)
        out.append((tr, process_trial(tr, **PARAMS.as_kwargs())))
    return out


def test_trials_frame_schema_order_and_values():
    pairs = _cohort()
    df = trials_frame(pairs)
    assert df.schema == pl.Schema(TRIALS_SCHEMA)
    assert df.height == sum(s.n_steps for _, s in pairs)
    keys = df.select("participant", "condition", "trial").unique(maintain_order=True).rows()
    assert keys == [("p01", "full", "2"), ("p01", "half", "10"), ("p02", "empty", "1")]
    assert df.filter(pl.col("condition") == "half")["label"].is_null().all()
    assert set(df.filter(pl.col("condition") == "empty")["label"]) == {"not_careful"}
    tr, seg = pairs[2]
    one = df.filter(pl.col("participant") == "p01", pl.col("trial") == "2")
    np.testing.assert_array_equal(one["step"].to_numpy(), np.arange(seg.n_steps))
    np.testing.assert_array_equal(one["x"].to_numpy(), seg.x)
    np.testing.assert_array_equal(one["xdot"].to_numpy(), seg.xdot)
    np.testing.assert_array_equal(one.select("vx", "vy", "vz").to_numpy(), seg.velocity)
    np.testing.assert_array_equal(one.select("px", "py", "pz").to_numpy(), seg.position)
    assert one["synthetic"].all() and set(one["task"]) == {"handover"}
    assert trials_frame(pairs[::-1]).equals(df)
    with pytest.raises(ValueError, match="duplicate"):
        trials_frame(pairs + pairs[:1])
    assert trials_frame([]).schema == pl.Schema(TRIALS_SCHEMA)


def test_summary_frame():
    pairs = _cohort()
    df = summary_frame(pairs)
    assert df.schema == pl.Schema(SUMMARY_SCHEMA)
    assert df.height == 3
    assert df["participant"].to_list() == ["p01", "p01", "p02"]
    row = df.row(2, named=True)
    seg = pairs[0][1]
    assert row["duration_s"] == seg.duration_s and row["peak_speed"] == seg.peak_speed
    assert row["reach_distance"] == seg.x[0] and row["onset_time_s"] == seg.onset_time_s
    assert row["path_length"] == pytest.approx(np.linalg.norm(ONE.delta), abs=0.01)
    assert row["n_steps"] == seg.n_steps
    assert not row["ran_on"] and row["n_glitches"] == 0
    assert summary_frame(pairs[::-1]).equals(df)


def _key(r) -> tuple[str, str, str, str]:
    return (r.participant, r.object, r.condition, r.trial)


@pytest.fixture(scope="module")
def cfg() -> dict:
    return yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def run(tmp_path_factory, cfg):
    """Ingest and kinematics of p03 and p07, then collect."""
    return run_stages(tmp_path_factory.mktemp("stages"), cfg)


def test_strict_kinematics_raises_naming_the_file(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    write_still(logs / STILL)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np03\thandover\tno\t\n")
    ingest_participant(logs, "p03", cfg, tmp_path / "mcap", tmp_path / "i.tsv")
    with pytest.raises(StrictModeError, match=STILL):
        kinematics_participant(tmp_path / "i.tsv", {**cfg, "strict": True}, tmp_path / "s.parquet",
                               tmp_path / "su.parquet", tmp_path / "k.tsv")


def test_kinematics_manifest_covers_accepted(run) -> None:
    for p in PARTICIPANTS:
        accepted = sorted(_key(r) for r in run["ingest"][p] if r.status == "accepted")
        kin = run["kin"][p]
        assert sorted(_key(r) for r in kin) == accepted
        assert all(r.stage == "kinematics" for r in kin)
    bad = [r for p in PARTICIPANTS for r in run["kin"][p] if r.status == "rejected"]
    assert sorted(r.source for r in bad) == sorted({STILL} | truth_rejects(PARTICIPANTS, "kinematics"))
    for r in bad:
        assert r.reason.startswith(r.source + ": ") and len(r.reason) > len(r.source) + 10


def test_trials_are_accepted_minus_kinematics_rejections(run) -> None:
    res = run["res"]
    ok = {_key(r) for p in PARTICIPANTS for r in run["kin"][p] if r.status == "accepted"}
    trials = pl.read_parquet(res / "trials.parquet")
    summary = pl.read_parquet(res / "trial_summary.parquet")
    keys = ["participant", "object", "condition", "trial"]
    assert set(trials.select(keys).unique().iter_rows()) == ok
    assert set(summary.select(keys).iter_rows()) == ok
    assert summary.height == len(ok)
    n, n_bad = run["collect"]
    assert n == len(ok)
    assert n_bad == len(truth_rejects(PARTICIPANTS)) + 1
    for col in ("label", "task", "synthetic", "step", "t", "x", "xdot"):
        assert col in trials.columns
    assert trials["x"].is_finite().all() and trials["xdot"].is_finite().all()
    assert (trials["x"] >= 0).all()
    assert set(trials.filter(pl.col("participant") == "p07")["task"].unique()) == {"pick-place"}
    # steps run 0..n-1 per trial, in order
    per = trials.group_by(keys).agg(pl.col("step").min().alias("lo"), pl.col("step").max().alias("hi"), pl.len().alias("n"))
    assert (per["lo"] == 0).all() and (per["hi"] == per["n"] - 1).all()


def test_rejected_tsv_lists_both_stages(run) -> None:
    rows = read_manifest(run["res"] / "ingest" / "rejected.tsv")
    assert all(r.status == "rejected" and r.reason for r in rows)
    by_source = {r.source: r.stage for r in rows}
    assert len(by_source) == len(rows)
    assert by_source[STILL] == "kinematics"
    assert {s for s, st in by_source.items() if st == "ingest"} == truth_rejects(PARTICIPANTS, "ingest")
    assert {s for s, st in by_source.items() if st == "kinematics"} == (
        {STILL} | truth_rejects(PARTICIPANTS, "kinematics"))
    # every input file is accounted for: in trials.parquet or in rejected.tsv, not both
    trials = pl.read_parquet(run["res"] / "trial_summary.parquet")
    in_trials = {f"{p}/{o}/{c}/{t}" for p, o, c, t in trials.select("participant", "object", "condition", "trial").iter_rows()}
    in_rejected = {f"{r.participant}/{r.object}/{r.condition}/{r.trial}" for r in rows}
    assert not in_trials & in_rejected
    files = {f.relative_to(run["logs"]).with_suffix("").as_posix() for p in PARTICIPANTS
             for f in discover_trials(run["logs"], p)}
    assert in_trials | in_rejected == files


def test_collect_is_deterministic(run, tmp_path: Path) -> None:
    res = run["res"]
    # the same inputs in another order give the same bytes
    collect(
        [res / "kinematics" / f"{p}.parquet" for p in reversed(PARTICIPANTS)],
        [res / "kinematics" / f"{p}.summary.parquet" for p in reversed(PARTICIPANTS)],
        [res / stage / f"{p}.tsv" for p in reversed(PARTICIPANTS) for stage in ("kinematics", "ingest")],
        tmp_path / "trials.parquet", tmp_path / "trial_summary.parquet", tmp_path / "rejected.tsv",
    )
    for a, b in (("trials.parquet", "trials.parquet"), ("trial_summary.parquet", "trial_summary.parquet"),
                 ("ingest/rejected.tsv", "rejected.tsv")):
        assert (res / a).read_bytes() == (tmp_path / b).read_bytes(), a


def test_kinematics_all_rejected_writes_empty_tables(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    write_still(logs / STILL)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np03\thandover\tno\t\n")
    ingest_participant(logs, "p03", cfg, tmp_path / "mcap", tmp_path / "i.tsv")
    rows = kinematics_participant(tmp_path / "i.tsv", cfg, tmp_path / "s.parquet", tmp_path / "su.parquet",
                                  tmp_path / "k.tsv")
    assert [r.status for r in rows] == ["rejected"]
    assert pl.read_parquet(tmp_path / "s.parquet").height == 0
    n, bad = collect([tmp_path / "s.parquet"], [tmp_path / "su.parquet"], [tmp_path / "i.tsv", tmp_path / "k.tsv"],
                     tmp_path / "t.parquet", tmp_path / "ts.parquet", tmp_path / "r.tsv")
    assert (n, bad) == (0, 1)



def test_streams_towards_the_participants_other_end_points(run, cfg) -> None:
    """The causal streams: one per accepted trial, towards a target known before the motion."""
    res = run["res"]
    for p in PARTICIPANTS:
        steps = pl.read_parquet(res / "kinematics" / f"{p}.parquet")
        streams = pl.read_parquet(res / "kinematics" / f"{p}.stream.parquet")
        keys = lambda df: set(df.select("participant", "object", "condition", "trial").unique().iter_rows())  # noqa: E731
        assert keys(streams) == keys(steps)
        last = streams.group_by("participant", "object", "condition", "trial").agg(
            pl.col("active").any(), pl.col("stop_reason").first(), pl.col("target_source").first())
        assert last["active"].all()
        if p == "p07":  # pick and place: the place location
            assert set(last["target_source"]) == {"fixed point from the config"}
        else:
            n = last.height
            assert set(last["target_source"]) == {f"mean end point of the participant's {n - 1} other trials"}
        assert set(last["stop_reason"]) <= {"stop", "turn", "end"}
