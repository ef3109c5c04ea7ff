"""Rerun recordings: one trial (tracked point, classifier beliefs, decisions, robot), or robot runs alone.

:func:`record_trial` writes one ``.rrd`` file per trial; :func:`record_robot_runs`
writes the robot-only demo recording (several runs side by side). Both log the
robot with the same function, so a robot looks the same in both. Files are
written to disk (no viewer is spawned) through a temporary name and an atomic
rename (:func:`carefulness.io.atomic.atomic_path`). This module knows nothing of
the classifier's or the robot's internals and imports neither: its inputs are
plain data (a polars frame of per-step values, a dict of decisions, a
:class:`RobotTrack` of numpy arrays, built from a simulated run with
:meth:`RobotTrack.from_track`).

Identity
    * recording id: ``uuid5(RECORDING_NAMESPACE, trial_key)``, the same for every
      write of the same trial (see :func:`recording_id_for`);
    * application id: ``carefulness:<participant>:<object>:<condition>:<trial>``
      (see :func:`application_id_for`). Rerun 0.41 requires application ids to
      be *entry names* (``[A-Za-z0-9_\\-: \\[\\]]``) and rewrites any other id
      (e.g. one with ``/``) into a hashed form, so the key's ``/`` become ``:``
      and other characters become ``_``. The recording *name* property holds
      the trial key itself (or the title).

Timelines
    * ``time``: duration [s] from motion onset (the ``t`` column; the robot's
      sim time plus :attr:`RobotTrack.time_offset_s`);
    * ``frame``: sequence, the trial's ``step`` column (not used by robot data).

Entity tree (trial part; about 15 entities)::

    /info                          TextDocument (static): trial, synthetic note, decisions
    /log                           TextLog at the decision times (+ synthetic note at t0)
    /capture/path                  LineStrips3D (static): tracked point path [m], capture
                                   frame, one strip per run of the leading belief
                                   (blue not careful, orange careful, grey tie)
    /capture/point                 Points3D over time: the tracked point, coloured by leader
    /plots/x                       Scalars: x [m], distance to target
    /plots/xdot/measured           Scalars: measured xdot [m/s]
    /plots/xdot/f_careful          Scalars: careful model f_careful(x) [m/s]
    /plots/xdot/f_not_careful      Scalars: not-careful model f_not_careful(x) [m/s]
    /plots/belief/paper_careful    Scalars: paper classifier b_careful
    /plots/belief/paper_not_careful Scalars: paper classifier b_not_careful
    /plots/belief/llr_careful      Scalars: LLR classifier P(careful)   (if present)
    /plots/belief/baseline_careful Scalars: baseline P(careful)         (if present)
    /plots/belief/decision/<name>  Scalars + SeriesPoints: one marker per decided
                                   classifier at its decision time, value = its
                                   P(careful) there

Robot part (when a :class:`RobotTrack` is given; one entity per body)::

    /robot/bodies/<body>           Transform3D over time (world frame of the sim) plus
                                   the body's static shapes (Boxes3D / Ellipsoids3D /
                                   Capsules3D in the body frame)
    /robot/cup                     Transform3D over time + static Cylinders3D
    /robot/liquid                  Points3D over time (world frame)     (if present)
    /plots/robot/torque            Scalars, 7 series: joint torques [N m]
    /plots/robot/tilt              Scalars: gripper tilt from upright [deg]

Robot runs alone (:func:`record_robot_runs`, one subtree per run ``<run>``, e.g.
``careful`` and ``not_careful``; each on the ``time`` timeline from its own start
plus its ``time_offset_s``)::

    /<run>/robot/...               as /robot/... above
    /<run>/plots/torque, /<run>/plots/tilt   as /plots/robot/... above

Determinism: the recording id, application id, entity paths, timelines and
every logged value depend only on the inputs, so two writes of the same trial
compare equal with ``rerun rrd compare`` (see :func:`compare_rrd`). The bytes
are *not* identical: Rerun 0.41 stamps every row id and chunk id with a
time-based TUID (wall-clock nanoseconds plus a random counter), and the
blueprint store gets a random store id and random view/container UUIDs; the
Python SDK offers no way to fix them. Recording properties (which carry a
wall-clock start time) are not sent; no ``log_time`` / ``log_tick`` timeline
is written.
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
import uuid
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import polars as pl
import rerun as rr
import rerun.blueprint as rrb

from carefulness.io.atomic import atomic_path

__all__ = [
    "RECORDING_NAMESPACE",
    "RobotTrack",
    "Shape",
    "SimTrack",
    "application_id_for",
    "compare_rrd",
    "read_rrd",
    "record_robot_runs",
    "record_trial",
    "recording_id_for",
    "rerun_cli",
    "verify_rrd",
]

#: Namespace of the deterministic recording ids (uuid5 of the trial key).
RECORDING_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "https://carefulness/rrd/trial")

#: RGB colours of the labels (matplotlib tab10 blue / orange) and of a tie.
COLORS: dict[str, tuple[int, int, int]] = {
    "not_careful": (31, 119, 180),
    "careful": (255, 127, 14),
    "tie": (150, 150, 150),
}
#: Series colours of the other classifiers and of the measured / model velocities.
_SERIES_COLORS: dict[str, tuple[int, int, int]] = {
    "x": (60, 60, 60),
    "measured": (60, 60, 60),
    "llr": (44, 160, 44),
    "baseline": (148, 103, 189),
}
#: Probability-of-careful column of each known classifier.
_CLASSIFIER_COLUMNS: dict[str, str] = {
    "paper": "b_careful",
    "llr": "p_careful_llr",
    "baseline": "p_careful_baseline",
}
_REQUIRED_COLUMNS = (
    "step", "t", "x", "xdot", "px", "py", "pz",
    "f_not_careful", "f_careful", "b_not_careful", "b_careful",
)
_APP_ID_BAD = re.compile(r"[^A-Za-z0-9_\- \[\]]")
#: A valid Rerun application id (an entry name).
_APP_ID_OK = re.compile(r"[A-Za-z0-9_\-: \[\]]+")

#: One static shape of a robot body: ``(kind, size, offset)`` or
#: ``(kind, size, offset, quat_xyzw)``, in the body frame, MuJoCo conventions:
#: ``"box"`` size = 3 half-extents [m]; ``"sphere"`` size = (radius,) [m];
#: ``"capsule"`` size = (radius, half_length) [m], axis along the local z,
#: centred on ``offset`` [m]; the optional quaternion rotates the shape in the
#: body frame.
Shape = tuple[Any, ...]


@dataclass(eq=False)
class RobotTrack:
    """A simulated robot run, as arrays (nothing of the simulator).

    All positions are in the simulation's world frame [m]; quaternions are
    unit ``(x, y, z, w)``.

    Attributes:
        t: sim time of each sample [s] from the robot's start, shape (T,),
            non-decreasing.
        body_names: names of the bodies, length nb (entity names, escaped).
        body_pos: body frame origins [m], shape (T, nb, 3).
        body_quat: body orientations, shape (T, nb, 4), xyzw.
        shapes: per body (same order as ``body_names``), its static shapes,
            see :data:`Shape`. May be shorter than nb or hold empty lists.
        cup_pos: cup frame origin [m], shape (T, 3).
        cup_quat: cup orientation, shape (T, 4), xyzw.
        joint_torque: joint torques [N m], shape (T, 7).
        gripper_tilt_deg: tilt of the gripper from upright [deg], shape (T,).
        liquid: liquid particle positions [m], shape (T, n, 3), or None.
        time_offset_s: added to ``t`` to place the run on the trial's ``time``
            timeline [s] (the caller sets it to the motion's end, or passes
            ``t`` already offset and leaves 0).
        cup_size: cup cylinder ``(radius, height)`` [m], centred on the cup frame.
        liquid_radius: radius [m] of the liquid particles; required with ``liquid``.
        body_color: RGB of the robot's shapes.

    Build it from a simulated run with :meth:`from_track` (the field names of
    ``carefulness.robot.pick_place.PickPlaceTrack``).
    """

    t: np.ndarray
    body_names: Sequence[str]
    body_pos: np.ndarray
    body_quat: np.ndarray
    shapes: Sequence[Sequence[Shape]]
    cup_pos: np.ndarray
    cup_quat: np.ndarray
    joint_torque: np.ndarray
    gripper_tilt_deg: np.ndarray
    liquid: np.ndarray | None = None
    time_offset_s: float = 0.0
    cup_size: tuple[float, float] = (0.04, 0.10)
    liquid_radius: float | None = None
    body_color: tuple[int, int, int] = (200, 200, 210)

    @classmethod
    def from_track(cls, track: SimTrack, *, time_offset_s: float = 0.0) -> RobotTrack:
        """The recording's view of a simulated run (e.g. ``PickPlaceResult.track``), placed at ``time_offset_s`` [s].

        Copies the fields of the same names (see :class:`SimTrack`); nothing of the simulator is imported.
        """
        return cls(
            t=track.t, body_names=track.body_names, body_pos=track.body_pos, body_quat=track.body_quat,
            shapes=track.shapes, cup_pos=track.cup_pos, cup_quat=track.cup_quat, joint_torque=track.joint_torque,
            gripper_tilt_deg=track.gripper_tilt_deg, liquid=track.liquid, time_offset_s=time_offset_s,
            cup_size=tuple(track.cup_size), liquid_radius=track.liquid_radius,
        )

    def __post_init__(self) -> None:
        self.t = np.ascontiguousarray(self.t, dtype=np.float64)
        self.body_names = [str(n) for n in self.body_names]
        nb, n_t = len(self.body_names), self.t.shape[0]
        arrays = {
            "body_pos": (n_t, nb, 3), "body_quat": (n_t, nb, 4), "cup_pos": (n_t, 3),
            "cup_quat": (n_t, 4), "joint_torque": (n_t, 7), "gripper_tilt_deg": (n_t,),
        }
        if self.t.ndim != 1:
            raise ValueError(f"RobotTrack: t must be 1-D, got shape {self.t.shape}")
        for name, shape in arrays.items():
            value = np.ascontiguousarray(getattr(self, name), dtype=np.float64)
            if value.shape != shape:
                raise ValueError(f"RobotTrack: {name} has shape {value.shape}, expected {shape}")
            setattr(self, name, value)
        if self.liquid is not None:
            self.liquid = np.ascontiguousarray(self.liquid, dtype=np.float64)
            if self.liquid.ndim != 3 or self.liquid.shape[0] != n_t or self.liquid.shape[2] != 3:
                raise ValueError(f"RobotTrack: liquid has shape {self.liquid.shape}, expected ({n_t}, n, 3)")
            if self.liquid_radius is None or not self.liquid_radius > 0:
                raise ValueError(f"RobotTrack: liquid needs a positive liquid_radius [m], got {self.liquid_radius!r}")
        if len(self.shapes) > nb:
            raise ValueError(f"RobotTrack: {len(self.shapes)} shape lists for {nb} bodies")
        for body_shapes in self.shapes:
            for shape in body_shapes:
                _check_shape(shape)


class SimTrack(Protocol):
    """What :meth:`RobotTrack.from_track` reads from a simulated run (``PickPlaceTrack`` has these fields)."""

    t: np.ndarray
    body_names: Sequence[str]
    body_pos: np.ndarray
    body_quat: np.ndarray
    shapes: Sequence[Sequence[Shape]]
    cup_pos: np.ndarray
    cup_quat: np.ndarray
    joint_torque: np.ndarray
    gripper_tilt_deg: np.ndarray
    liquid: np.ndarray | None
    cup_size: tuple[float, float]
    liquid_radius: float


def _check_shape(shape: Shape) -> None:
    kind = shape[0]
    n_size = {"box": 3, "sphere": 1, "capsule": 2}.get(kind)
    if n_size is None:
        raise ValueError(f"RobotTrack: unknown shape kind {kind!r} (box, sphere, capsule)")
    if len(shape) not in (3, 4) or len(shape[1]) != n_size or len(shape[2]) != 3:
        raise ValueError(f"RobotTrack: bad {kind} shape {shape!r}: (kind, size[{n_size}], offset[3][, quat_xyzw])")
    if len(shape) == 4 and len(shape[3]) != 4:
        raise ValueError(f"RobotTrack: bad shape quaternion {shape[3]!r}")


# --------------------------------------------------------------------------- ids


def recording_id_for(trial_key: str) -> str:
    """The deterministic recording id of a trial: ``uuid5(RECORDING_NAMESPACE, key)``."""
    return str(uuid.uuid5(RECORDING_NAMESPACE, trial_key))


def application_id_for(trial_key: str) -> str:
    """``carefulness:<participant>:<object>:<condition>:<trial>``, a valid Rerun entry name.

    Each ``/``-separated part of the key is kept, with characters Rerun does
    not accept in an application id replaced by ``_``.
    """
    parts = [_APP_ID_BAD.sub("_", p) for p in trial_key.strip("/").split("/")]
    return ":".join(["carefulness", *parts])


# ---------------------------------------------------------------------- recording


def _leader(b_nc: np.ndarray, b_c: np.ndarray) -> np.ndarray:
    """Per step: 1 careful leads, -1 not careful leads, 0 tie."""
    return np.sign(b_c - b_nc).astype(np.int8)


def _leader_colors(lead: np.ndarray) -> np.ndarray:
    table = np.array([COLORS["not_careful"], COLORS["tie"], COLORS["careful"]], dtype=np.uint8)
    return table[lead.astype(np.int64) + 1]


def _path_strips(pos: np.ndarray, lead: np.ndarray) -> tuple[list[np.ndarray], np.ndarray]:
    """Split the path into runs of constant leader (and of finite samples).

    Each strip also holds the first point of the following run so the path
    stays continuous. Returns the strips and one RGB colour per strip.
    """
    finite = np.isfinite(pos).all(axis=1)
    n = pos.shape[0]
    strips: list[np.ndarray] = []
    colors: list[int] = []
    start = 0
    while start < n:
        if not finite[start]:
            start += 1
            continue
        end = start + 1
        while end < n and finite[end] and lead[end] == lead[start]:
            end += 1
        stop = end + 1 if end < n and finite[end] else end
        if stop - start >= 2:
            strips.append(pos[start:stop])
            colors.append(int(lead[start]))
        start = end
    return strips, _leader_colors(np.array(colors, dtype=np.int8))


def _info_markdown(
    trial_key: str, title: str | None, synthetic: bool, decisions: Mapping[str, Mapping[str, Any]],
    n_steps: int, t_end: float, robot: RobotTrack | None, truth: str,
) -> str:
    parts = trial_key.strip("/").split("/")
    condition = parts[2] if len(parts) >= 3 else ""
    lines = [f"# {title or trial_key}", ""]
    if synthetic:
        lines += [
            "> **Synthetic data.** This trial is from the synthetic demo cohort "
            "(generated by carefulness.synth), not a real motion-capture recording.",
            "",
        ]
    lines += [
        f"- trial: `{trial_key}`",
        f"- condition: `{condition}` (true label: `{truth}`)",
        f"- steps: {n_steps}, duration {t_end:.3f} s from motion onset",
        "- colours: blue = not careful leads, orange = careful leads, grey = tie",
        "",
        "| classifier | label | decision step | decision time [s] |",
        "|---|---|---|---|",
    ]
    for name in sorted(decisions):
        d = decisions[name]
        step = d.get("decision_step")
        time = d.get("decision_time_s")
        lines.append(
            f"| {name} | {d.get('label', '')} | {'-' if step is None else step} | "
            f"{'-' if time is None else f'{float(time):.3f}'} |"
        )
    if robot is not None:
        lines += [
            "",
            f"Robot: {len(robot.body_names)} bodies, {robot.t.shape[0]} samples, "
            f"starts at t = {robot.time_offset_s:.3f} s.",
        ]
    return "\n".join(lines) + "\n"


def _send_scalar(
    rec: rr.RecordingStream, entity: str, index: list[rr.TimeColumn], values: np.ndarray,
    name: str, color: tuple[int, int, int], width: float = 2.0,
) -> None:
    rec.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[width]), static=True)
    rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=np.asarray(values, np.float64)))


def _decision_row(steps_col: np.ndarray, t: np.ndarray, decision: Mapping[str, Any]) -> tuple[int | None, float | None]:
    """Row index and time [s] of a decision (None if undecided or not found)."""
    step = decision.get("decision_step")
    if step is None:
        return None, None
    rows = np.flatnonzero(steps_col == int(step))
    row = int(rows[0]) if rows.size else None
    time = decision.get("decision_time_s")
    if time is None and row is not None:
        time = float(t[row])
    return row, None if time is None else float(time)


def _blueprint(trial_key: str, robot: RobotTrack | None) -> rrb.Blueprint:
    spatial: list[Any] = [rrb.Spatial3DView(origin="/capture", name="Tracked point (capture frame)")]
    if robot is not None:
        spatial.append(rrb.Spatial3DView(origin="/robot", name="Robot (sim world frame)"))
    spatial.append(rrb.TextDocumentView(origin="/info", name="Trial"))
    series: list[Any] = [
        rrb.TimeSeriesView(origin="/plots/x", name="x: distance to target [m]"),
        rrb.TimeSeriesView(origin="/plots/xdot", name="xdot measured vs f_i(x) [m/s]"),
        rrb.TimeSeriesView(
            origin="/plots/belief", name="beliefs / P(careful)",
            axis_y=rrb.ScalarAxis(range=(0.0, 1.0)),
        ),
    ]
    if robot is not None:
        series += [
            rrb.TimeSeriesView(origin="/plots/robot/torque", name="joint torques [N m]"),
            rrb.TimeSeriesView(origin="/plots/robot/tilt", name="gripper tilt [deg]"),
        ]
    series.append(rrb.TextLogView(origin="/log", name="Events"))
    root = rrb.Horizontal(
        rrb.Vertical(*spatial, row_shares=[3] * (len(spatial) - 1) + [1]),
        rrb.Vertical(*series),
        column_shares=[2, 3],
    )
    _number_blueprint(root, uuid.uuid5(RECORDING_NAMESPACE, f"blueprint/{trial_key}"))
    return rrb.Blueprint(root, rrb.TimePanel(timeline="time", expanded=True), collapse_panels=True)


def _number_blueprint(root: Any, namespace: uuid.UUID) -> None:
    """Replace the random view / container UUIDs (``uuid4`` in rerun.blueprint) by uuid5s.

    Makes the blueprint's entity paths (``/view/<id>``, ``/container/<id>``)
    the same on every write; numbering is depth-first order.
    """
    stack, i = [root], 0
    while stack:
        node = stack.pop(0)
        node.id = uuid.uuid5(namespace, str(i))
        i += 1
        if isinstance(node, rrb.Container):
            stack.extend(node.contents)


def _log_robot(rec: rr.RecordingStream, robot: RobotTrack, *, root: str = "/robot",
               plots: str = "/plots/robot") -> None:
    """Robot bodies, cup and liquid under ``root``, torque / tilt series under ``plots``, on the ``time`` timeline.

    The one function that logs a robot: :func:`record_trial` and :func:`record_robot_runs` both use it.
    """
    index = [rr.TimeColumn("time", duration=robot.t + float(robot.time_offset_s))]
    shapes = list(robot.shapes) + [[]] * (len(robot.body_names) - len(robot.shapes))
    color = [robot.body_color]
    for b, name in enumerate(robot.body_names):
        entity = f"{root}/bodies/{rr.escape_entity_path_part(name)}"
        rec.send_columns(
            entity, indexes=index,
            columns=rr.Transform3D.columns(translation=robot.body_pos[:, b], quaternion=robot.body_quat[:, b]),
        )
        by_kind: dict[str, list[Shape]] = {}
        for shape in shapes[b]:
            by_kind.setdefault(shape[0], []).append(shape)
        for kind, group in by_kind.items():
            offsets = np.array([s[2] for s in group], dtype=np.float64)
            quats = np.array([s[3] if len(s) == 4 else (0.0, 0.0, 0.0, 1.0) for s in group], dtype=np.float64)
            if kind == "box":
                arch: Any = rr.Boxes3D(
                    half_sizes=[s[1] for s in group], centers=offsets, quaternions=quats,
                    colors=color, fill_mode="solid",
                )
            elif kind == "sphere":
                radii = [float(s[1][0]) for s in group]
                arch = rr.Ellipsoids3D(
                    half_sizes=[(r, r, r) for r in radii], centers=offsets, colors=color, fill_mode="solid",
                )
            else:  # capsule: MuJoCo (radius, half_length) centred -> Rerun endpoints (0,0,0), (0,0,L)
                radius = np.array([float(s[1][0]) for s in group])
                half = np.array([float(s[1][1]) for s in group])
                axis_z = _rotate(quats, np.array([0.0, 0.0, 1.0]))
                arch = rr.Capsules3D(
                    lengths=2.0 * half, radii=radius, translations=offsets - axis_z * half[:, None],
                    quaternions=quats, colors=color, fill_mode="solid",
                )
            rec.log(entity, arch, static=True)
    rec.send_columns(
        f"{root}/cup", indexes=index,
        columns=rr.Transform3D.columns(translation=robot.cup_pos, quaternion=robot.cup_quat),
    )
    radius, height = robot.cup_size
    rec.log(f"{root}/cup", rr.Cylinders3D(lengths=[height], radii=[radius], centers=[(0.0, 0.0, 0.0)],
                                         colors=[(220, 40, 40)], fill_mode="solid"), static=True)
    if robot.liquid is not None:
        n_t, n_p, _ = robot.liquid.shape
        rec.log(f"{root}/liquid", rr.Points3D.from_fields(radii=[float(robot.liquid_radius)],
                                                          colors=[(60, 140, 230)]), static=True)
        rec.send_columns(
            f"{root}/liquid", indexes=index,
            columns=rr.Points3D.columns(positions=robot.liquid.reshape(-1, 3)).partition([n_p] * n_t),
        )
    tab10 = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
             (140, 86, 75), (227, 119, 194)]
    rec.log(f"{plots}/torque", rr.SeriesLines(colors=tab10, names=[f"tau_{j + 1}" for j in range(7)]),
            static=True)
    rec.send_columns(
        f"{plots}/torque", indexes=index,
        columns=rr.Scalars.columns(scalars=robot.joint_torque.reshape(-1)).partition([7] * robot.t.shape[0]),
    )
    _send_scalar(rec, f"{plots}/tilt", index, robot.gripper_tilt_deg, "gripper tilt [deg]", (80, 80, 80))


def _rotate(quat_xyzw: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vector ``v`` (3,) by each unit quaternion xyzw in (k, 4); returns (k, 3)."""
    q = np.asarray(quat_xyzw, dtype=np.float64)
    u, w = q[:, :3], q[:, 3:4]
    t = 2.0 * np.cross(u, np.broadcast_to(v, u.shape))
    return v + w * t + np.cross(u, t)


def record_trial(
    path: str | Path,
    *,
    trial_key: str,
    steps: pl.DataFrame,
    decisions: Mapping[str, Mapping[str, Any]],
    synthetic: bool,
    title: str | None = None,
    robot: RobotTrack | None = None,
) -> None:
    """Write one trial's Rerun recording to ``path`` (``.rrd``), atomically.

    Args:
        path: the output file; its folder is created. Written through a
            temporary name and renamed, so a reader never sees half a file.
        trial_key: ``participant/object/condition/trial``; sets the recording
            id (uuid5) and the application id (see module docstring).
        steps: one row per trial step, sorted by ``step``: ``step`` (int, the
            ``frame`` timeline), ``t`` [s] from motion onset (the ``time``
            timeline), ``x`` [m] distance to target, ``xdot`` [m/s],
            ``px, py, pz`` [m] tracked point in the capture frame,
            ``f_not_careful, f_careful`` [m/s] the models' velocity at x,
            ``b_not_careful, b_careful`` paper beliefs in [0, 1]; optional
            ``p_careful_llr``, ``p_careful_baseline`` (probabilities in [0, 1]).
        decisions: classifier name (``paper``, ``llr``, ``baseline``, ...) ->
            ``{"label": "careful"|"not_careful", "decision_step": int|None,
            "decision_time_s": float|None}``. A marker is drawn at each
            decision (time from ``decision_time_s``, else from the step's ``t``).
        synthetic: the trial comes from the synthetic demo cohort; a visible
            note says so (``/info`` and ``/log``).
        title: recording name and heading of ``/info`` (default: the key).
        robot: optional simulated robot run, logged under ``/robot``.

    Raises:
        ValueError: a required column is missing or the frame is empty.
    """
    missing = [c for c in _REQUIRED_COLUMNS if c not in steps.columns]
    if missing:
        raise ValueError(f"record_trial({trial_key}): steps lacks columns {missing}")
    if steps.height == 0:
        raise ValueError(f"record_trial({trial_key}): steps is empty")

    def col(name: str) -> np.ndarray:
        return steps.get_column(name).cast(pl.Float64).fill_null(np.nan).to_numpy()

    step = steps.get_column("step").cast(pl.Int64).to_numpy()
    t = col("t")
    pos = np.stack([col("px"), col("py"), col("pz")], axis=1)
    b_nc, b_c = col("b_not_careful"), col("b_careful")
    lead = _leader(np.nan_to_num(b_nc, nan=0.5), np.nan_to_num(b_c, nan=0.5))
    index = [rr.TimeColumn("time", duration=t), rr.TimeColumn("frame", sequence=step)]
    present = {name for name, c in _CLASSIFIER_COLUMNS.items() if c in steps.columns}

    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(
            application_id_for(trial_key), recording_id=recording_id_for(trial_key), send_properties=False,
        )
        rec.set_log_time_enabled(False)
        rec.save(tmp, default_blueprint=_blueprint(trial_key, robot))
        rec.send_recording_name(title or trial_key)

        rec.log("/info", rr.TextDocument(
            _info_markdown(trial_key, title, synthetic, decisions, steps.height, float(np.nanmax(t)), robot,
                           truth=str(steps["label"][0]) if "label" in steps.columns and steps["label"][0] else "none"),
            media_type=rr.MediaType.MARKDOWN,
        ), static=True)

        # 3D: static path coloured by leader, plus the moving point.
        strips, strip_colors = _path_strips(pos, lead)
        if strips:
            rec.log("/capture/path", rr.LineStrips3D(strips, colors=strip_colors, radii=[0.002]), static=True)
        finite = np.isfinite(pos).all(axis=1)
        if finite.any():
            sel = [rr.TimeColumn("time", duration=t[finite]), rr.TimeColumn("frame", sequence=step[finite])]
            rec.log("/capture/point", rr.Points3D.from_fields(radii=[0.01]), static=True)
            rec.send_columns("/capture/point", indexes=sel, columns=rr.Points3D.columns(
                positions=pos[finite], colors=_leader_colors(lead[finite])))

        # Time series, one bulk send per entity.
        _send_scalar(rec, "/plots/x", index, col("x"), "x [m]", _SERIES_COLORS["x"])
        _send_scalar(rec, "/plots/xdot/measured", index, col("xdot"), "xdot measured", _SERIES_COLORS["measured"])
        _send_scalar(rec, "/plots/xdot/f_careful", index, col("f_careful"), "f_careful(x)", COLORS["careful"])
        _send_scalar(rec, "/plots/xdot/f_not_careful", index, col("f_not_careful"), "f_not_careful(x)",
                     COLORS["not_careful"])
        _send_scalar(rec, "/plots/belief/paper_careful", index, b_c, "paper b_careful", COLORS["careful"])
        _send_scalar(rec, "/plots/belief/paper_not_careful", index, b_nc, "paper b_not_careful",
                     COLORS["not_careful"])
        for name in ("llr", "baseline"):
            if name in present:
                _send_scalar(rec, f"/plots/belief/{name}_careful", index, col(_CLASSIFIER_COLUMNS[name]),
                             f"{name} P(careful)", _SERIES_COLORS[name], width=1.5)

        # Decisions: a point marker per classifier and a text log entry.
        log_t: list[float] = []
        log_step: list[int] = []
        log_text: list[str] = []
        log_level: list[str] = []
        if synthetic:
            log_t.append(float(np.nanmin(t)))
            log_step.append(int(step[0]))
            log_text.append("Synthetic data: this trial is from the synthetic demo cohort.")
            log_level.append("WARN")
        for name in sorted(decisions):
            d = decisions[name]
            row, time = _decision_row(step, t, d)
            label = str(d.get("label", ""))
            if time is None:
                log_t.append(float(np.nanmax(t)))
                log_step.append(int(step[-1]))
                log_text.append(f"{name}: no decision before the motion ended; final label {label}")
                log_level.append("INFO")
                continue
            frame = int(d["decision_step"])
            log_t.append(time)
            log_step.append(frame)
            log_text.append(f"{name} decides {label} at step {frame} (t = {time:.3f} s)")
            log_level.append("INFO")
            column = _CLASSIFIER_COLUMNS.get(name)
            if row is None or column is None or column not in steps.columns:
                continue
            value = float(col(column)[row])
            entity = f"/plots/belief/decision/{rr.escape_entity_path_part(name)}"
            rec.log(entity, rr.SeriesPoints(
                colors=[COLORS.get(label, COLORS["tie"])], markers=["diamond"], marker_sizes=[6.0],
                names=[f"{name} decision: {label}"],
            ), static=True)
            rec.send_columns(entity, indexes=[rr.TimeColumn("time", duration=[time]),
                                              rr.TimeColumn("frame", sequence=[frame])],
                             columns=rr.Scalars.columns(scalars=[value]))
        if log_t:
            order = np.argsort(np.array(log_t), kind="stable")
            rec.send_columns(
                "/log",
                indexes=[rr.TimeColumn("time", duration=np.array(log_t)[order]),
                         rr.TimeColumn("frame", sequence=np.array(log_step, dtype=np.int64)[order])],
                columns=rr.TextLog.columns(text=[log_text[i] for i in order], level=[log_level[i] for i in order]),
            )

        if robot is not None:
            _log_robot(rec, robot)

        rec.flush()
        rec.disconnect()


def _robot_runs_blueprint(application_id: str, names: Sequence[str]) -> rrb.Blueprint:
    columns = [
        rrb.Vertical(
            rrb.Spatial3DView(origin=f"/{name}/robot", name=f"{name} (sim world frame)"),
            rrb.TimeSeriesView(origin=f"/{name}/plots/torque", name=f"{name}: joint torques [N m]"),
            rrb.TimeSeriesView(origin=f"/{name}/plots/tilt", name=f"{name}: gripper tilt [deg]"),
            row_shares=[3, 1, 1],
        )
        for name in names
    ]
    root = rrb.Horizontal(*columns)
    _number_blueprint(root, uuid.uuid5(RECORDING_NAMESPACE, f"blueprint/{application_id}"))
    return rrb.Blueprint(root, rrb.TimePanel(timeline="time", expanded=True), collapse_panels=True)


def record_robot_runs(path: str | Path, runs: Mapping[str, RobotTrack], *, application_id: str) -> None:
    """Write simulated robot runs, side by side, as one Rerun recording at ``path`` (``.rrd``), atomically.

    Args:
        path: the output file; its folder is created; written through a
            temporary name and renamed.
        runs: run name (an entity path part, e.g. ``careful``) -> its track;
            each run is logged under ``/<name>/`` (see the module docstring)
            by the same function as the robot of :func:`record_trial`.
        application_id: the Rerun application id, e.g.
            ``carefulness:robot_demo`` (letters, digits, ``_-: []``); the
            recording id is ``uuid5(RECORDING_NAMESPACE, application_id)``.

    Raises:
        ValueError: no runs, a bad run name or application id.
    """
    if not runs:
        raise ValueError("record_robot_runs: no runs to record")
    if _APP_ID_OK.fullmatch(application_id) is None:
        raise ValueError(f"record_robot_runs: application id {application_id!r} must be letters, digits, '_-: []'")
    names = [str(n) for n in runs]
    bad = [n for n in names if not n or rr.escape_entity_path_part(n) != n]
    if bad:
        raise ValueError(f"record_robot_runs: run names {bad} are not plain entity names (letters, digits, _ -)")
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(application_id, recording_id=recording_id_for(application_id),
                                 send_properties=False)
        rec.set_log_time_enabled(False)
        rec.save(tmp, default_blueprint=_robot_runs_blueprint(application_id, names))
        rec.send_recording_name(f"robot: {', '.join(names)}")
        for name, track in runs.items():
            _log_robot(rec, track, root=f"/{name}/robot", plots=f"/{name}/plots")
        rec.flush()
        rec.disconnect()


# ------------------------------------------------------------------ verification


def rerun_cli() -> str:
    """Path of the ``rerun`` CLI of this environment (beside the interpreter, else on PATH)."""
    beside = Path(sys.executable).parent / "rerun"
    if beside.exists():
        return str(beside)
    found = shutil.which("rerun")
    if found is None:
        raise FileNotFoundError("rerun CLI not found beside the interpreter nor on PATH")
    return found


def verify_rrd(path: str | Path) -> list[str]:
    """Verify an ``.rrd`` with ``rerun rrd verify`` and return its recording's entity paths.

    Runs ``rerun rrd verify <path>`` (0.41: loads every chunk, checks the
    footers); raises ``RuntimeError`` with its output if it fails. The entity
    paths (sorted, e.g. ``/plots/x``) are those of the recording store, read
    with ``rerun.chunk.RrdReader`` (blueprint stores excluded).
    """
    proc = subprocess.run([rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise RuntimeError(f"rerun rrd verify {path} failed ({proc.returncode}):\n{proc.stdout}\n{proc.stderr}")
    return sorted({entity for entity, _ in read_rrd(path)})


def read_rrd(path: str | Path) -> list[tuple[str, Any]]:
    """All chunks of the recording store of an ``.rrd`` as ``(entity_path, pyarrow.RecordBatch)``."""
    from rerun.chunk import RrdReader

    return [(chunk.entity_path, chunk.to_record_batch()) for chunk in RrdReader(str(path)).store().stream()]


def compare_rrd(a: str | Path, b: str | Path) -> bool:
    """True if two ``.rrd`` files hold the same data (``rerun rrd compare --unordered``)."""
    proc = subprocess.run([rerun_cli(), "rrd", "compare", "--unordered", str(a), str(b)],
                          capture_output=True, text=True, check=False)
    return proc.returncode == 0
