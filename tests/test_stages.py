"""The workflow stages as functions over files, on a tiny copy of the demo cohort.

p03 (legacy CSV, with files the readers must reject) and p07 (pick and place),
plus one still recording that ingest accepts and kinematics rejects.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path

import numpy as np
import polars as pl
import pytest
import yaml

from carefulness import mcaplog
from carefulness.io.layout import discover_trials
from carefulness.stages import (
    MANIFEST_COLUMNS,
    ManifestRow,
    StrictModeError,
    collect,
    ingest_participant,
    kinematics_participant,
    read_tsv,
    write_tsv,
)

REPO = Path(__file__).resolve().parents[1]
PARTICIPANTS = ("p03", "p07")
STILL = "p03/mug/empty/still.csv"


def truth_rejects(participants) -> set[str]:
    """Files the generator says a reader must reject (logs/synthetic_truth.tsv)."""
    with (REPO / "logs" / "synthetic_truth.tsv").open(encoding="utf-8") as fh:
        return {r["path"] for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in participants and r["reject"]}


def make_logs(root: Path, participants=PARTICIPANTS) -> Path:
    root.mkdir(parents=True)
    for p in participants:
        shutil.copytree(REPO / "logs" / p, root / p)
    lines = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
    rows = [lines[0]] + [ln for ln in lines[1:] if ln.split("\t")[0] in participants]
    (root / "participants.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    return root


def write_still(path: Path) -> None:
    """A legacy t,x,y,z recording of a hand that never moves (noise only): readable, no reach."""
    rng = np.random.default_rng(0)
    t = np.arange(240) / 120
    pos = np.array([0.1, 0.2, 0.9]) + 0.0001 * rng.normal(size=(t.size, 3))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{a:.6f},{b:.6f},{c:.6f},{d:.6f}\n" for a, (b, c, d) in zip(t, pos)))


@pytest.fixture(scope="module")
def cfg() -> dict:
    return yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def run(tmp_path_factory, cfg):
    """Ingest and kinematics of p03 and p07, then collect."""
    base = tmp_path_factory.mktemp("stages")
    logs = make_logs(base / "logs")
    write_still(logs / STILL)
    res = base / "results"
    out = {"logs": logs, "res": res, "ingest": {}, "kin": {}}
    tasks = {"p03": "handover", "p07": "pick-place"}
    for p in PARTICIPANTS:
        # as the workflow calls it: task and synthetic from the participants.tsv row
        out["ingest"][p] = ingest_participant(logs, p, cfg, res / "mcap" / p, res / "ingest" / f"{p}.tsv",
                                              task=tasks[p], synthetic=True)
        out["kin"][p] = kinematics_participant(
            res / "ingest" / f"{p}.tsv", cfg, res / "kinematics" / f"{p}.parquet",
            res / "kinematics" / f"{p}.summary.parquet", res / "kinematics" / f"{p}.tsv",
        )
    out["collect"] = collect(
        [res / "kinematics" / f"{p}.parquet" for p in PARTICIPANTS],
        [res / "kinematics" / f"{p}.summary.parquet" for p in PARTICIPANTS],
        [res / stage / f"{p}.tsv" for stage in ("ingest", "kinematics") for p in PARTICIPANTS],
        res / "trials.parquet", res / "trial_summary.parquet", res / "ingest" / "rejected.tsv",
    )
    return out


def _key(r: ManifestRow) -> tuple[str, str, str, str]:
    return (r.participant, r.object, r.condition, r.trial)


# --------------------------------------------------------------------------- ingest


def test_every_file_in_manifest_exactly_once(run) -> None:
    logs = run["logs"]
    for p in PARTICIPANTS:
        rows = run["ingest"][p]
        files = [f.relative_to(logs).as_posix() for f in discover_trials(logs, p)]
        assert sorted(r.source for r in rows) == sorted(files)  # none dropped, none twice
        assert {r.status for r in rows} <= {"accepted", "rejected"}
        assert all(r.stage == "ingest" for r in rows)
        assert read_tsv(run["res"] / "ingest" / f"{p}.tsv") == sorted(
            rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage))


def test_intended_bad_files_rejected_with_reason(run) -> None:
    rejected = {r.source: r for p in PARTICIPANTS for r in run["ingest"][p] if r.status == "rejected"}
    want = truth_rejects(PARTICIPANTS)
    assert want, "the demo cohort has bad files for p03"
    assert set(rejected) == want
    for src, r in rejected.items():
        assert src in r.reason  # the reason names the file
        assert r.output == ""
        assert not (run["res"] / "mcap" / r.participant / r.object / r.condition / f"{r.trial}.mcap").exists()


def test_accepted_files_have_mcap_with_identity(run, cfg) -> None:
    n = 0
    for p in PARTICIPANTS:
        for r in run["ingest"][p]:
            if r.status != "accepted":
                continue
            assert not Path(r.output).is_absolute()  # relative to the manifest's folder
            out = (run["res"] / "ingest" / r.output).resolve()
            assert out == (run["res"] / "mcap" / p / r.object / r.condition / f"{r.trial}.mcap").resolve()
            assert out.is_file() and r.reason == ""
            n += 1
    assert n == 20 + 30 + 1 - len(truth_rejects(PARTICIPANTS))
    # spot-check the contents of one of each task
    tr = mcaplog.read_trial(run["res"] / "mcap" / "p07" / "blue-mug" / "full" / "3.mcap")
    assert (tr.id.participant, tr.id.object, tr.id.condition, tr.id.trial) == ("p07", "blue-mug", "full", "3")
    assert tr.task == "pick-place" and tr.body == cfg["tasks"]["pick-place"]["body"]
    assert tr.label == "careful" and tr.synthetic
    assert tr.source_path == "p07/blue-mug/full/3.csv"  # relative: outputs do not depend on where logs live
    tr = mcaplog.read_trial(run["res"] / "mcap" / "p03" / "red-cup" / "empty" / "1_right.mcap")
    assert tr.task == "handover" and tr.body == "wrist" and tr.label == "not_careful"


def test_no_temporaries_left(run) -> None:
    leftovers = [p for p in run["res"].rglob(".*") if p.is_file()]
    assert leftovers == []


def _one_p07_file(tmp_path: Path, synthetic: str) -> Path:
    logs = tmp_path / "logs"
    (logs / "p07" / "blue-mug" / "empty").mkdir(parents=True)
    shutil.copy(REPO / "logs" / "p07" / "blue-mug" / "empty" / "1.csv", logs / "p07" / "blue-mug" / "empty" / "1.csv")
    (logs / "participants.tsv").write_text(f"participant\ttask\tsynthetic\tnotes\np07\tpick-place\t{synthetic}\t\n")
    return logs


def test_task_from_participants_tsv(tmp_path: Path, cfg) -> None:
    logs = _one_p07_file(tmp_path, "no")
    rows = ingest_participant(logs, "p07", cfg, tmp_path / "mcap", tmp_path / "m.tsv")
    assert [r.status for r in rows] == ["accepted"]
    tr = mcaplog.read_trial(tmp_path / rows[0].output)
    assert tr.task == "pick-place" and tr.body == "cup" and tr.synthetic is False


def test_synthetic_from_participants_tsv(tmp_path: Path, cfg) -> None:
    logs = _one_p07_file(tmp_path, "yes")
    rows = ingest_participant(logs, "p07", cfg, tmp_path / "mcap", tmp_path / "m.tsv")
    assert mcaplog.read_trial(tmp_path / rows[0].output).synthetic is True


def test_strict_mode_raises_naming_the_file(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    (logs / "p03" / "plastic-cup" / "full").mkdir(parents=True)
    for name in ("3_right.csv", "4_right.csv"):  # 4_right is too short
        src = REPO / "logs" / "p03" / "plastic-cup" / "full" / name
        shutil.copy(src, logs / "p03" / "plastic-cup" / "full" / name)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np03\thandover\tyes\t\n")
    manifest = tmp_path / "m.tsv"
    with pytest.raises(StrictModeError, match=r"p03/plastic-cup/full/4_right\.csv"):
        ingest_participant(logs, "p03", {**cfg, "strict": True}, tmp_path / "mcap", manifest)
    assert not manifest.exists()  # no manifest claiming success
    # the same files without strict: one accepted, one rejected
    rows = ingest_participant(logs, "p03", cfg, tmp_path / "mcap", manifest)
    assert [(r.trial, r.status) for r in rows] == [("3_right", "accepted"), ("4_right", "rejected")]


def test_strict_kinematics_raises_naming_the_file(tmp_path: Path, cfg) -> None:
    logs = tmp_path / "logs"
    write_still(logs / STILL)
    (logs / "participants.tsv").write_text("participant\ttask\tsynthetic\tnotes\np03\thandover\tno\t\n")
    ingest_participant(logs, "p03", cfg, tmp_path / "mcap", tmp_path / "i.tsv")
    with pytest.raises(StrictModeError, match=STILL):
        kinematics_participant(tmp_path / "i.tsv", {**cfg, "strict": True}, tmp_path / "s.parquet",
                               tmp_path / "su.parquet", tmp_path / "k.tsv")


# --------------------------------------------------------------------------- kinematics and collect


def test_kinematics_manifest_covers_accepted(run) -> None:
    for p in PARTICIPANTS:
        accepted = sorted(_key(r) for r in run["ingest"][p] if r.status == "accepted")
        kin = run["kin"][p]
        assert sorted(_key(r) for r in kin) == accepted
        assert all(r.stage == "kinematics" for r in kin)
    bad = [r for p in PARTICIPANTS for r in run["kin"][p] if r.status == "rejected"]
    assert [r.source for r in bad] == [STILL]
    assert bad[0].reason.startswith(STILL + ": ") and len(bad[0].reason) > len(STILL) + 10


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
    rows = read_tsv(run["res"] / "ingest" / "rejected.tsv")
    assert all(r.status == "rejected" and r.reason for r in rows)
    by_source = {r.source: r.stage for r in rows}
    assert len(by_source) == len(rows)
    assert by_source[STILL] == "kinematics"
    assert {s for s, st in by_source.items() if st == "ingest"} == truth_rejects(PARTICIPANTS)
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


# --------------------------------------------------------------------------- manifests


def test_write_read_tsv_round_trip(tmp_path: Path) -> None:
    rows = [
        ManifestRow("p02", "mug", "full", "2", "p02/mug/full/2.csv", "ingest", "accepted", "", "out/2.mcap"),
        ManifestRow("p01", "red cup", "empty", "1_right", "p01/red cup/empty/1_right.csv", "kinematics", "rejected",
                    'p01/red cup/empty/1_right.csv:3: "quoted", comma; ünïcode'),
        ManifestRow("p01", "", "", "x", "p01/x.csv", "ingest", "rejected", "not in the layout"),
    ]
    path = tmp_path / "m.tsv"
    write_tsv(path, rows)
    back = read_tsv(path)
    assert back == sorted(rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage))
    text = path.read_text(encoding="utf-8")
    assert text.splitlines()[0].split("\t") == list(MANIFEST_COLUMNS)
    assert text.endswith("\n") and "\r" not in text
    # the order of the input does not change the file
    write_tsv(tmp_path / "m2.tsv", list(reversed(rows)))
    assert (tmp_path / "m2.tsv").read_bytes() == path.read_bytes()


def test_tabs_and_newlines_in_reason_stay_one_row(tmp_path: Path) -> None:
    rows = [ManifestRow("p01", "o", "c", "t", "s", "ingest", "rejected", "a\tb\nc")]
    write_tsv(tmp_path / "m.tsv", rows)
    assert len((tmp_path / "m.tsv").read_bytes().splitlines()) == 2
    (back,) = read_tsv(tmp_path / "m.tsv")
    assert back.reason == "a b c"


def test_carriage_return_in_reason_stays_one_row(tmp_path: Path) -> None:
    rows = [ManifestRow("p01", "o", "c", "t", "s", "ingest", "rejected", "line 3: 'x\r' garbled\r\nrest")]
    write_tsv(tmp_path / "m.tsv", rows)
    (back,) = read_tsv(tmp_path / "m.tsv")
    assert back.status == "rejected" and "\r" not in back.reason


def test_write_tsv_empty(tmp_path: Path) -> None:
    write_tsv(tmp_path / "m.tsv", [])
    assert read_tsv(tmp_path / "m.tsv") == []
    assert (tmp_path / "m.tsv").read_text() == "\t".join(MANIFEST_COLUMNS) + "\n"


def test_read_tsv_refuses_other_files(tmp_path: Path) -> None:
    f = tmp_path / "x.tsv"
    f.write_text("a\tb\n1\t2\n")
    with pytest.raises(ValueError, match="not a carefulness manifest"):
        read_tsv(f)


def _replay_table(participant: str, obj: str, condition: str, trial: str, final_xy: tuple[float, float]) -> "pl.DataFrame":
    """A replay table as the replay stage writes it: a minimum-jerk reach with beliefs."""
    import numpy as np
    import polars as pl

    n = 90
    s = np.linspace(0.0, 1.0, n)
    g = 10 * s**3 - 15 * s**4 + 6 * s**5
    x = 0.2 * (1 - g)
    b = 0.5 + 0.3 * g * (1 if condition == "full" else -1)
    return pl.DataFrame({
        "participant": participant, "object": obj, "condition": condition, "trial": trial,
        "label": "careful" if condition == "full" else "not_careful", "task": "handover", "synthetic": True,
        "step": np.arange(n, dtype=np.int32), "t": s * 0.75, "x": x, "xdot": np.gradient(x, s * 0.75),
        "px": final_xy[0] - x, "py": np.full(n, final_xy[1]), "pz": np.full(n, 1.0), "speed": np.abs(np.gradient(x)),
        "f_not_careful": -x * 4, "f_careful": -x * 2, "b_not_careful": 1 - b, "b_careful": b, "error": np.zeros(n),
        "llr": np.zeros(n), "p_careful_llr": b, "p_careful_baseline": b,
        "label_paper": (b > 0.5).astype(np.int8), "label_llr": (b > 0.5).astype(np.int8),
        "label_baseline": (b > 0.5).astype(np.int8),
    })


def test_robot_participant_handles_each_trial_as_decided(tmp_path: Path, cfg) -> None:
    """The robot stage: mode from the decision, fill from the condition, one verified .rrd per trial."""
    import polars as pl

    from carefulness.record import verify_rrd
    from carefulness.stages import cup_position, prediction_schema, robot_participant

    replay = tmp_path / "replay" / "p01"
    origin = cfg["robot"]["mocap_origin"]["handover"]
    trials = {("red-cup", "empty", "1"): (origin[0] + 0.5, origin[1]), ("red-cup", "full", "1"): tuple(origin)}
    preds = []
    for (o, c, t), xy in trials.items():
        out = replay / o / c / f"{t}.parquet"
        out.parent.mkdir(parents=True, exist_ok=True)
        _replay_table("p01", o, c, t, xy).write_parquet(out)
        label = "careful" if c == "full" else "not_careful"
        for clf in ("paper", "llr", "baseline"):
            preds.append({"participant": "p01", "object": o, "condition": c, "trial": t, "task": "handover",
                          "synthetic": True, "split": "train", "true_label": label, "classifier": clf,
                          "predicted_label": label, "decision_step": 10, "decision_time_s": 0.08,
                          "p_careful": 0.8 if label == "careful" else 0.2, "committed": None, "n_steps": 90,
                          "duration_s": 0.75})
    pred_path = tmp_path / "p01.predictions.parquet"
    pl.DataFrame(preds, schema=prediction_schema()).write_parquet(pred_path)
    n = robot_participant(replay, pred_path, cfg, tmp_path / "rrd" / "p01", tmp_path / "robot.parquet")
    assert n == 2
    out = pl.read_parquet(tmp_path / "robot.parquet").sort("condition")
    assert out["mode"].to_list() == ["not_careful", "careful"]
    assert out["torque_violations"].to_list() == [0, 0] and out["placed"].all()
    assert out.filter(pl.col("condition") == "empty")["n_spheres"][0] == 0
    assert out.filter(pl.col("condition") == "full")["spilled_fraction"][0] == 0.0  # careful never spills
    # the empty trial ended 0.5 m off: its cup is clipped to the edge of the pick region
    half = cfg["robot"]["pick_half_extent"][0]
    assert abs(out.filter(pl.col("condition") == "empty")["cup_x"][0] - (cfg["robot"]["pick_center"][0] + half)) < 1e-12
    assert cup_position(origin, "handover", cfg)[:2] == tuple(cfg["robot"]["pick_center"])
    rrd = tmp_path / "rrd" / "p01" / "red-cup" / "full" / "1.rrd"
    entities = verify_rrd(rrd)
    assert "/robot/cup" in entities and "/plots/belief/paper_careful" in entities
