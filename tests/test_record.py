"""Tests of carefulness.record: one Rerun .rrd per trial, and the robot-only recording, read back with the
rerun CLI and SDK."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from carefulness.record import (
    CLASSIFIER_COLORS,
    COLORS,
    TRIALS_APPLICATION_ID,
    ObjectShape,
    RobotTrack,
    application_id_for,
    compare_rrd,
    rrd_content,
    read_rrd,
    record_robot_runs,
    record_trial,
    recording_id_for,
    verify_rrd,
    write_blueprint,
)

KEY = "p01/red_cup/full/3"
N = 150

BASE_ENTITIES = {"/info", "/log", "/capture/path", "/capture/point", "/plots/x", "/plots/xdot", "/plots/belief"}


def make_steps(n: int = N, optional: bool = True) -> pl.DataFrame:
    """A careful-looking trial: x decays to 0; b_careful rises from 0.5 (leader flips at step 0)."""
    t = np.arange(n) / 120.0
    x = 0.5 * np.exp(-3.0 * t)
    b_c = np.clip(0.5 + 0.004 * (np.arange(n) - 10), 0.0, 1.0)
    cols = {
        "step": np.arange(n, dtype=np.int64) + 5,
        "t": t, "x": x, "xdot": -1.5 * x,
        "px": 0.3 + x, "py": 0.1 * t, "pz": np.full(n, 0.9),
        "f_not_careful": -2.0 * x, "f_careful": -1.2 * x,
        "b_not_careful": 1.0 - b_c, "b_careful": b_c,
    }
    if optional:
        cols["p_careful_llr"] = np.linspace(0.5, 0.99, n)
        cols["p_careful_baseline"] = np.linspace(0.5, 0.7, n)
    return pl.DataFrame(cols)


DECISIONS = {
    "paper": {"label": "careful", "decision_step": 45, "decision_time_s": 40 / 120.0},
    "llr": {"label": "careful", "decision_step": 30, "decision_time_s": None},
    "baseline": {"label": "not_careful", "decision_step": None, "decision_time_s": None},
}


def make_robot(n_t: int = 40) -> RobotTrack:
    """Two links and a two-body gripper group; the cup at the origin; 5 of 20 drops out of the cup from step 30."""
    rng = np.random.default_rng(0)
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n_t, 4, 1))
    liquid = rng.uniform(-0.02, 0.02, size=(n_t, 20, 3))
    liquid[30:, :5] += np.array([0.5, 0.0, -0.3])
    return RobotTrack(
        t=np.arange(n_t) * 0.04,  # one sample per drawn 3D frame (POSE_PERIOD_S), so every sample is drawn
        body_names=["link_1", "link_2", "gripper/base", "gripper/finger"],
        body_pos=rng.normal(size=(n_t, 4, 3)),
        body_quat=quat,
        shapes=[
            [("box", (0.05, 0.05, 0.1), (0.0, 0.0, 0.1))],
            [("sphere", (0.06,), (0.0, 0.0, 0.0)), ("capsule", (0.04, 0.15), (0.0, 0.0, 0.2), (0.0, 0.0, 0.0, 1.0))],
            [("box", (0.03, 0.03, 0.03), (0.0, 0.0, 0.0))],
            [("box", (0.01, 0.01, 0.04), (0.0, 0.0, 0.05))],
        ],
        cup_pos=np.zeros((n_t, 3)),
        cup_quat=quat[:, 0],
        joint_torque=rng.normal(size=(n_t, 7)),
        gripper_tilt_deg=np.linspace(0.0, 12.0, n_t),
        liquid=liquid,
        time_offset_s=2.0,
        liquid_radius=0.005,
        fill=0.9,
        furniture=[("table", (0.8, -0.2, 0.2), (0.2, 0.25, 0.2), (140, 102, 76, 255)),
                   ("shelf", (0.8, 0.3, 0.275), (0.15, 0.15, 0.275), (89, 89, 102, 255))],
    )


def chunks_of(path: Path, entity: str, component: str) -> list:
    """Temporal record batches of ``entity`` holding ``component``."""
    return [rb for e, rb in read_rrd(path) if e == entity and component in rb.schema.names]


@pytest.fixture(scope="module")
def rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "p01" / "trial.rrd"
    record_trial(path, trial_key=KEY, steps=make_steps(), decisions=DECISIONS, synthetic=True, title="demo")
    return path


@pytest.fixture(scope="module")
def robot_rrd(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "robot.rrd"
    record_trial(path, trial_key=KEY, steps=make_steps(optional=False), decisions=DECISIONS,
                 synthetic=False, robot=make_robot())
    return path


def test_verifies_and_has_entities(rrd: Path) -> None:
    entities = set(verify_rrd(rrd))
    assert BASE_ENTITIES | {"/plots/belief/decision/paper", "/plots/belief/decision/llr"} <= entities
    assert "/plots/belief/decision/baseline" not in entities  # undecided: no marker
    assert len(entities - {"/__properties"}) <= 10  # few entities: each chunk costs kilobytes
    (names,) = chunks_of(rrd, "/plots/belief", "SeriesLines:names")
    assert names.column("SeriesLines:names").to_pylist() == [["paper P(careful)", "llr P(careful)",
                                                               "baseline P(careful)"]]
    assert not any(p.name.endswith(".tmp.rrd") for p in rrd.parent.iterdir())


def test_ids_and_blueprint(rrd: Path, tmp_path: Path) -> None:
    from rerun.chunk import RrdReader

    reader = RrdReader(str(rrd))
    (store,) = reader.recordings()
    assert store.recording_id == recording_id_for(KEY)
    assert store.application_id == TRIALS_APPLICATION_ID == "carefulness"
    assert reader.blueprints() == []  # the layout is written once per folder, not into each trial
    assert application_id_for(KEY) == "carefulness:p01:red_cup:full:3"  # MCAP trial logs opened in Rerun
    rbl = write_blueprint(tmp_path / "trials.rbl")
    (bp,) = RrdReader(str(rbl)).blueprints()
    assert bp.application_id == TRIALS_APPLICATION_ID
    bp_entities = {c.entity_path for c in RrdReader(str(rbl)).store(store=bp).stream()}
    assert "/viewport" in bp_entities and "/time_panel" in bp_entities
    assert sum(e.startswith("/view/") and e.count("/") == 2 for e in bp_entities) == 9  # 3D x2, plots x5, text x2
    # Embedded on request: the same layout (deterministic view ids) inside the file.
    embedded = tmp_path / "e.rrd"
    record_trial(embedded, trial_key=KEY, steps=make_steps(), decisions=DECISIONS, synthetic=True,
                 robot=make_robot(), embed_blueprint=True)
    (ebp,) = RrdReader(str(embedded)).blueprints()
    assert {c.entity_path for c in RrdReader(str(embedded)).store(store=ebp).stream()} == bp_entities


def test_scalar_values_and_timelines_round_trip(rrd: Path) -> None:
    steps = make_steps()
    (rb,) = chunks_of(rrd, "/plots/x", "Scalars:scalars")
    values = np.array([v[0] for v in rb.column("Scalars:scalars").to_pylist()])
    (xd,) = chunks_of(rrd, "/plots/xdot", "Scalars:scalars")
    np.testing.assert_array_equal(np.array(xd.column("Scalars:scalars").to_pylist()),
                                  np.stack([steps["xdot"], steps["f_careful"], steps["f_not_careful"]], axis=1))
    np.testing.assert_array_equal(values, steps["x"].to_numpy())
    time_ns = rb.column("time").cast("int64").to_numpy()
    np.testing.assert_allclose(time_ns * 1e-9, steps["t"].to_numpy(), atol=1e-9)
    assert "frame" not in rb.schema.names  # the plots are on the time timeline; frame is on the point
    (point,) = chunks_of(rrd, "/capture/point", "Points3D:positions")
    np.testing.assert_array_equal(point.column("frame").to_numpy(), steps["step"].to_numpy())


def test_point_coloured_by_leader_and_decision_markers(rrd: Path) -> None:
    steps = make_steps()
    (rb,) = chunks_of(rrd, "/capture/point", "Points3D:colors")
    colors = np.array([c[0] for c in rb.column("Points3D:colors").to_pylist()], dtype=np.uint32)
    rgb = lambda c: (c[0] << 24) | (c[1] << 16) | (c[2] << 8) | 255  # noqa: E731
    b_c = steps["b_careful"].to_numpy()
    assert colors[-1] == rgb(COLORS["careful"]) and b_c[-1] > 0.5
    assert colors[0] == rgb(COLORS["not_careful"]) and b_c[0] < 0.5
    # One marker per decided classifier, in its own colour, at its P(careful) then.
    (paper,) = chunks_of(rrd, "/plots/belief/decision/paper", "Scalars:scalars")
    assert paper.column("frame").to_pylist() == [45]
    assert paper.column("time").cast("int64").to_pylist()[0] == pytest.approx(40 / 120 * 1e9, abs=1)
    assert paper.column("Scalars:scalars").to_pylist() == [[b_c[40]]]
    assert paper.column("SeriesPoints:colors").to_pylist() == [[rgb(CLASSIFIER_COLORS["paper"])]]
    assert paper.column("SeriesPoints:names").to_pylist()[0][0].startswith("paper decides careful (P(careful) 0.")
    (llr,) = chunks_of(rrd, "/plots/belief/decision/llr", "Scalars:scalars")
    assert llr.column("time").cast("int64").to_pylist()[0] == pytest.approx(25 / 120 * 1e9, abs=1)
    assert llr.column("Scalars:scalars").to_pylist() == [[pytest.approx(0.5 + 0.49 * 25 / (N - 1))]]
    assert llr.column("SeriesPoints:colors").to_pylist() == [[rgb(CLASSIFIER_COLORS["llr"])]]


def test_synthetic_note(rrd: Path, robot_rrd: Path) -> None:
    (doc,) = chunks_of(rrd, "/info", "TextDocument:text")
    assert "synthetic demo cohort" in doc.column("TextDocument:text").to_pylist()[0][0]
    (log,) = chunks_of(rrd, "/log", "TextLog:text")
    texts = [t[0] for t in log.column("TextLog:text").to_pylist()]
    assert texts[0].startswith("Synthetic data") and any("paper decides careful at step 45" in t for t in texts)
    assert any("P(careful) = " in t for t in texts)
    (doc2,) = chunks_of(robot_rrd, "/info", "TextDocument:text")
    assert "synthetic" not in doc2.column("TextDocument:text").to_pylist()[0][0].lower()


def test_rewrite_is_same_data(rrd: Path, tmp_path: Path) -> None:
    again = tmp_path / "again.rrd"
    record_trial(again, trial_key=KEY, steps=make_steps(), decisions=DECISIONS, synthetic=True, title="demo")
    assert compare_rrd(rrd, again)
    from rerun.chunk import RrdReader

    other = tmp_path / "other.rrd"
    record_trial(other, trial_key="p02/red_cup/empty/1", steps=make_steps(), decisions=DECISIONS, synthetic=True)
    assert RrdReader(str(other)).recordings()[0].recording_id != recording_id_for(KEY)


def test_a_rewrite_with_nan_compares_equal_and_a_changed_value_does_not(tmp_path: Path) -> None:
    # As in the replay tables, the models' xdot is NaN at the first step: NaN must equal NaN, while the row ids
    # (time stamps) differ from one write to the next.
    first = pl.int_range(pl.len()) == 0
    steps = make_steps(optional=False).with_columns(
        pl.when(first).then(float("nan")).otherwise(pl.col(c)).alias(c) for c in ("f_careful", "f_not_careful"))

    def write(name: str, key: str = KEY, robot: RobotTrack | None = None) -> Path:
        path = tmp_path / name
        record_trial(path, trial_key=key, steps=steps, decisions=DECISIONS, synthetic=False, robot=robot or make_robot())
        return path

    a, b = write("a.rrd"), write("b.rrd")
    assert any("nan" in text for _, text in rrd_content(a)[1])
    assert a.read_bytes() != b.read_bytes() and compare_rrd(a, a) and compare_rrd(a, b)
    robot = make_robot()
    robot.joint_torque[5, 3] += 1e-9
    assert not compare_rrd(a, write("changed.rrd", robot=robot))
    assert not compare_rrd(a, write("other.rrd", key="p02/red_cup/empty/1"))  # another recording id


def test_robot_track(robot_rrd: Path) -> None:
    robot = make_robot()
    entities = set(verify_rrd(robot_rrd))
    assert {"/robot/links", "/robot/gripper", "/robot/gripper/shapes", "/robot/object", "/robot/object/cup",
            "/robot/object/water", "/robot/water_surface", "/robot/spilled", "/plots/robot/torque",
            "/plots/robot/tilt"} <= entities
    # The links: each shape's pose per row, posed from time 0 (the first sample again at 0, before the offset).
    (boxes,) = chunks_of(robot_rrd, "/robot/links", "Boxes3D:centers")
    t_ns = boxes.column("time").cast("int64").to_numpy()
    np.testing.assert_allclose(t_ns * 1e-9, np.concatenate([[0.0], robot.t + 2.0]), atol=1e-9)
    centers = np.array([v[0] for v in boxes.column("Boxes3D:centers").to_pylist()])
    np.testing.assert_allclose(centers[1:], robot.body_pos[:, 0] + [0.0, 0.0, 0.1], atol=1e-6)
    np.testing.assert_allclose(centers[0], centers[1])
    # The gripper group hangs from link_2 (the body before it): link_2's pose per row, the group's shapes
    # (link_2's sphere and capsule, the gripper's boxes) in that frame.
    (grip,) = chunks_of(robot_rrd, "/robot/gripper", "Transform3D:translation")
    np.testing.assert_allclose(np.array(grip.column("Transform3D:translation").to_pylist())[1:, 0],
                               robot.body_pos[:, 1], rtol=1e-6)
    (caps,) = chunks_of(robot_rrd, "/robot/gripper/shapes", "Capsules3D:translations")
    np.testing.assert_allclose(caps.column("Capsules3D:translations").to_pylist()[0][0], [0.0, 0.0, 0.05],
                               atol=1e-6)  # the capsule's first end, in link_2's frame
    assert chunks_of(robot_rrd, "/robot/gripper/shapes", "Ellipsoids3D:half_sizes")
    (fingers,) = chunks_of(robot_rrd, "/robot/gripper/shapes", "Boxes3D:centers")
    rel = np.array([v[1] for v in fingers.column("Boxes3D:centers").to_pylist()])
    assert rel.shape[0] <= robot.t.shape[0] + 1
    np.testing.assert_allclose(rel[0], robot.body_pos[0, 3] - robot.body_pos[0, 1] + [0.0, 0.0, 0.05], atol=1e-6)
    # Torques: 7 per row from the robot's start, plus an empty row at time 0 (the plot spans the whole trial).
    (tau,) = chunks_of(robot_rrd, "/plots/robot/torque", "Scalars:scalars")
    rows = sorted(zip(tau.column("time").cast("int64").to_pylist(), tau.column("Scalars:scalars").to_pylist()))
    assert rows[0] == (0, [])
    np.testing.assert_allclose(np.array([v for _, v in rows[1:]]), robot.joint_torque)
    # The water: full (0.9 of the vessel) until 5 of 20 drops leave the cup at step 30; they show as spilled.
    (water,) = chunks_of(robot_rrd, "/robot/object/water", "Cylinders3D:lengths")
    depth = [v[0] for v in water.column("Cylinders3D:lengths").to_pylist()]
    lo, hi = ObjectShape(name="x", shape="cup", color=(0, 0, 0), radius=0.039, height=0.1).vessel
    assert depth[0] == pytest.approx(0.9 * (hi - lo), rel=1e-5)
    assert depth[-1] == pytest.approx(0.9 * 0.75 * (hi - lo), rel=1e-5) and len(depth) == 2
    (spilled,) = chunks_of(robot_rrd, "/robot/spilled", "Points3D:positions")
    assert [len(v) for v in spilled.column("Points3D:positions").to_pylist()] == [5] * 10
    (radii,) = chunks_of(robot_rrd, "/robot/spilled", "Points3D:radii")
    assert radii.column("Points3D:radii").to_pylist()[0] == [pytest.approx(0.005)] * 5  # the track's own radius
    # The furniture: static boxes where the track puts them, see-through.
    static = [rb for e, rb in read_rrd(robot_rrd) if e == "/robot/furniture" and "Boxes3D:centers" in rb.schema.names]
    assert static and "time" not in static[0].schema.names
    np.testing.assert_allclose(static[0].column("Boxes3D:centers").to_pylist()[0], [b[1] for b in robot.furniture])
    np.testing.assert_allclose(static[0].column("Boxes3D:half_sizes").to_pylist()[0], [b[2] for b in robot.furniture])
    alpha = [c & 0xFF for c in static[0].column("Boxes3D:colors").to_pylist()[0]]
    assert alpha == [110, 110]


def test_bad_furniture_is_refused() -> None:
    robot = make_robot()
    for bad in ([("table", (0.0, 0.0), (0.1, 0.1, 0.1), (1, 2, 3))], [("table", (0.0, 0.0, 0.0), (0.1, -0.1, 0.1), (1, 2, 3))],
                [("table", (0.0, 0.0, 0.0), (0.1, 0.1, 0.1), (1, 2, 300))], [("table",)]):
        with pytest.raises(ValueError, match="furniture"):
            RobotTrack(**{**robot.__dict__, "furniture": bad})


def test_3d_drawn_at_25_hz_plots_at_the_track_rate(tmp_path: Path) -> None:
    from carefulness.record import POSE_PERIOD_S, pose_samples

    t = np.arange(251) * 0.02  # the simulation's 50 Hz track
    drawn = pose_samples(t)
    assert POSE_PERIOD_S == 0.04 and drawn.tolist() == list(range(0, 251, 2))
    assert pose_samples(np.arange(10) * 0.03).tolist() == [0, 2, 3, 4, 6, 7, 8, 9]  # first in each 40 ms, and the last
    robot = make_robot()
    robot = RobotTrack(**{**{k: getattr(robot, k) for k in robot.__dataclass_fields__}, "t": np.arange(40) * 0.02})
    path = tmp_path / "r.rrd"
    record_trial(path, trial_key=KEY, steps=make_steps(), decisions=DECISIONS, synthetic=False, robot=robot)
    (boxes,) = chunks_of(path, "/robot/links", "Boxes3D:centers")
    assert boxes.num_rows == 1 + 20 + 1  # time 0, every second sample, and the last one
    (tau,) = chunks_of(path, "/plots/robot/torque", "Scalars:scalars")
    assert tau.num_rows == 1 + 40


def test_objects_drawn_as_themselves(tmp_path: Path) -> None:
    flute = ObjectShape(name="champagne", shape="flute", color=(230, 230, 200, 90), radius=0.035, height=0.22,
                        stem_height=0.11, foot_radius=0.035)
    mug = ObjectShape(name="blue-mug", shape="mug", color=(30, 60, 200), radius=0.041, height=0.095, handle=0.03)
    assert mug.color == (30, 60, 200, 255) and flute.vessel == (0.11, 0.22)
    for obj, parts in ((flute, {"/robot/object/flute"}), (mug, {"/robot/object/mug", "/robot/object/mug_1"})):
        path = tmp_path / f"{obj.name}.rrd"
        record_trial(path, trial_key=KEY, steps=make_steps(), decisions=DECISIONS, synthetic=False,
                     robot=make_robot(), obj=obj)
        assert parts <= set(verify_rrd(path))
        (cyl,) = chunks_of(path, f"/robot/object/{obj.shape}", "Cylinders3D:radii")
        assert cyl.column("Cylinders3D:radii").to_pylist()[0][0] == pytest.approx(obj.radius)
    (stem,) = chunks_of(tmp_path / "champagne.rrd", "/robot/object/flute", "Cylinders3D:lengths")
    assert len(stem.column("Cylinders3D:lengths").to_pylist()[0]) == 3  # bowl, stem, foot
    with pytest.raises(ValueError, match="shape"):
        ObjectShape(name="x", shape="bottle", color=(0, 0, 0), radius=0.1, height=0.1)
    with pytest.raises(ValueError, match="flute"):
        ObjectShape(name="x", shape="flute", color=(0, 0, 0), radius=0.1, height=0.1)
    assert ObjectShape.from_config("red-cup", {"shape": "cup", "color": [200, 0, 0, 100], "radius": 0.045,
                                               "height": 0.12}).color == (200, 0, 0, 100)


def test_size_of_a_trial_recording(tmp_path: Path) -> None:
    # 250 robot rows of 21 bodies and a 170-step person: small because every column is sent once per entity.
    n_t = 250
    rng = np.random.default_rng(1)
    names = [f"link{i}" for i in range(7)] + [f"gripper/b{i}" for i in range(14)]
    quat = np.tile([0.0, 0.0, 0.0, 1.0], (n_t, 21, 1))
    robot = RobotTrack(
        t=np.arange(n_t) * 0.02, body_names=names, body_pos=rng.normal(size=(n_t, 21, 3)), body_quat=quat,
        shapes=[[("capsule", (0.06, 0.1), (0.0, 0.0, 0.0))]] * 7 + [[("box", (0.01, 0.01, 0.01), (0.0, 0.0, 0.0))]] * 14,
        cup_pos=rng.normal(size=(n_t, 3)), cup_quat=quat[:, 0], joint_torque=rng.normal(size=(n_t, 7)),
        gripper_tilt_deg=rng.normal(size=n_t), liquid=np.zeros((n_t, 20, 3)), liquid_radius=0.005, fill=0.9,
        time_offset_s=1.4)
    robot.body_pos[:, 7:] = robot.body_pos[:, 7:8]  # the gripper moves rigidly
    path = tmp_path / "big.rrd"
    record_trial(path, trial_key=KEY, steps=make_steps(170), decisions=DECISIONS, synthetic=True, robot=robot)
    assert path.stat().st_size < 200 * 1024


def test_bad_inputs(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="lacks columns"):
        record_trial(tmp_path / "a.rrd", trial_key=KEY, steps=make_steps().drop("xdot"), decisions={},
                     synthetic=False)
    with pytest.raises(ValueError, match="joint_torque"):
        r = make_robot()
        RobotTrack(**{**{k: getattr(r, k) for k in ("t", "body_names", "body_pos", "body_quat", "shapes",
                                                     "cup_pos", "cup_quat", "gripper_tilt_deg")},
                      "joint_torque": np.zeros((3, 7))})
    with pytest.raises(ValueError, match="liquid_radius"):
        r = make_robot()
        RobotTrack(**{**{k: getattr(r, k) for k in ("t", "body_names", "body_pos", "body_quat", "shapes",
                                                     "cup_pos", "cup_quat", "gripper_tilt_deg", "joint_torque",
                                                     "liquid")}})
    assert not list(tmp_path.iterdir())
    assert application_id_for("p 1/cup.v2/full/01") == "carefulness:p 1:cup_v2:full:01"


# ------------------------------------------------------------------ robot runs alone


def test_robot_runs_side_by_side(tmp_path: Path) -> None:
    runs = {"careful": make_robot(), "not_careful": make_robot(30)}
    path = tmp_path / "demo" / "robot.rrd"
    record_robot_runs(path, runs, application_id="carefulness:robot_demo")
    entities = set(verify_rrd(path))
    for name in runs:
        assert {f"/{name}/robot/links", f"/{name}/robot/object", f"/{name}/robot/object/water",
                f"/{name}/plots/torque", f"/{name}/plots/tilt"} <= entities
    assert "/careful/robot/spilled" in entities and "/not_careful/robot/spilled" not in entities  # 30 steps: no spill
    assert not any(e.startswith(("/plots", "/robot", "/info")) for e in entities)
    (tr,) = chunks_of(path, "/not_careful/robot/gripper", "Transform3D:translation")
    np.testing.assert_allclose(np.array(tr.column("Transform3D:translation").to_pylist())[1:, 0],
                               runs["not_careful"].body_pos[:, 1], rtol=1e-6)
    np.testing.assert_allclose(tr.column("time").cast("int64").to_numpy()[1:] * 1e-9, runs["not_careful"].t + 2.0,
                               atol=1e-9)
    from rerun.chunk import RrdReader

    (store,) = RrdReader(str(path)).recordings()
    assert store.application_id == "carefulness:robot_demo"
    assert store.recording_id == recording_id_for("carefulness:robot_demo")
    again = tmp_path / "again.rrd"
    record_robot_runs(again, runs, application_id="carefulness:robot_demo")
    assert compare_rrd(path, again)
    with pytest.raises(ValueError, match="no runs"):
        record_robot_runs(tmp_path / "x.rrd", {}, application_id="carefulness:robot_demo")
    with pytest.raises(ValueError, match="application id"):
        record_robot_runs(tmp_path / "x.rrd", runs, application_id="carefulness/robot demo")
    with pytest.raises(ValueError, match="run names"):
        record_robot_runs(tmp_path / "x.rrd", {"a/b": make_robot()}, application_id="carefulness:robot_demo")
    assert not (tmp_path / "x.rrd").exists()


def test_the_robot_demo_recording_from_simulated_runs(tmp_path: Path) -> None:
    # What `carefulness robot demo --rrd FILE` does: demo_runs, RobotTrack.from_track, record_robot_runs.
    from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
    from carefulness.robot.pick_place import demo_runs
    from carefulness.robot.trajectory import TaskParams

    results = demo_runs({"careful": CAREFUL, "not_careful": NOT_CAREFUL}, TaskParams(), record_every=100)
    assert results["careful"].placed and results["not_careful"].placed
    tracks = {name: RobotTrack.from_track(r.track) for name, r in results.items()}
    offset = RobotTrack.from_track(results["careful"].track, time_offset_s=1.5)
    np.testing.assert_array_equal(offset.t, tracks["careful"].t)
    assert offset.time_offset_s == 1.5 and tracks["careful"].time_offset_s == 0.0
    tr = results["careful"].track
    assert tracks["careful"].cup_size == tr.cup_size and tracks["careful"].liquid_radius == tr.liquid_radius
    np.testing.assert_array_equal(tracks["careful"].liquid, tr.liquid)
    path = tmp_path / "demo.rrd"
    record_robot_runs(path, tracks, application_id="carefulness:robot_demo")
    assert path.stat().st_size > 10_000
    entities = set(verify_rrd(path))
    assert {"/careful/robot/links", "/careful/robot/gripper/shapes", "/not_careful/robot/object",
            "/careful/plots/torque", "/careful/robot/furniture"} <= entities
    assert [b[0] for b in tracks["careful"].furniture] == ["table", "shelf"]


def test_record_never_imports_the_robot():
    code = ("import sys, carefulness.record; "
            "assert not [m for m in sys.modules if m.startswith('carefulness.robot')], sorted(sys.modules)")
    subprocess.run([sys.executable, "-c", code], check=True)


def test_many_recordings_in_one_process_leave_no_idle_threads(tmp_path: Path) -> None:
    # Rerun keeps two threads (and about 1 MiB) per RecordingStream until its dropped streams are swept;
    # the recorders sweep them, so a robot job recording hundreds of trials stays flat. Without the
    # sweep, 40 recordings leave 80 idle threads behind.
    import os

    def threads() -> int:
        return len(os.listdir(f"/proc/{os.getpid()}/task"))

    if not os.path.isdir(f"/proc/{os.getpid()}/task"):
        pytest.skip("needs Linux's /proc to count this process's threads")
    steps = make_steps(40, optional=False)
    record_trial(tmp_path / "warm.rrd", trial_key=KEY, steps=steps, decisions=DECISIONS, synthetic=True)
    before = threads()
    for i in range(40):
        record_trial(tmp_path / f"t{i % 3}.rrd", trial_key=f"p01/red_cup/full/{i}", steps=steps,
                     decisions=DECISIONS, synthetic=True)
    record_robot_runs(tmp_path / "runs.rrd", {"careful": make_robot(10)}, application_id="carefulness:test")
    assert threads() <= before + 4  # the last stream's own threads, at most
    # and the files are whole: the sweep only releases streams already flushed and dropped
    assert "/plots/x" in verify_rrd(tmp_path / "t0.rrd") and verify_rrd(tmp_path / "runs.rrd")
