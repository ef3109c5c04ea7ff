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
    * application id: :data:`TRIALS_APPLICATION_ID` (``carefulness``) for every
      trial, so that one blueprint (:func:`trial_blueprint`, written once per
      folder as ``trials.rbl`` by :func:`write_blueprint`) lays out all of them,
      and a participant's trials open side by side in one viewer;
    * recording name: the trial key (or the title).
    :func:`application_id_for` gives the per-trial id
    ``carefulness:<participant>:<object>:<condition>:<trial>`` (an entry name, as
    Rerun 0.41 requires) used for MCAP trial logs opened in Rerun.

Why the blueprint is not in each file: Rerun 0.41 stores every chunk with its
own Arrow schema and an entry in the file's footer, about 3 KiB each; a
blueprint of nine views is about 30 chunks, 60 to 90 KiB, more than a trial's
data. Each entity is likewise sent as few chunks as possible: all of its
columns at once, the poses of all of a kind of shape as instance columns of
one entity, rows that would draw the same thing left out.

Timelines
    * ``time``: duration [s] from motion onset (the ``t`` column; the robot's
      sim time plus :attr:`RobotTrack.time_offset_s`);
    * ``frame``: sequence, the trial's ``step`` column, on the tracked point, the
      events and the decisions (not on the plots, nor the robot).

Entity tree (trial part)::

    /info                          TextDocument (static): trial, colour key, synthetic note, decisions
    /log                           TextLog: synthetic note at t0, each decision (with its
                                   P(careful)), the robot's start
    /capture/path                  LineStrips3D (static): tracked point path [m], capture
                                   frame, one strip per run of the leading belief
                                   (blue not careful, orange careful, grey tie)
    /capture/point                 Points3D over time: the tracked point, coloured by leader
    /plots/x                       Scalars: x [m], distance to target
    /plots/xdot                    Scalars, 3 series: measured xdot, f_careful(x), f_not_careful(x) [m/s]
    /plots/belief                  Scalars, one series per classifier: P(careful) (the
                                   paper's b_careful, llr, baseline), in the classifier's colour
    /plots/belief/decision/<name>  Scalars + SeriesPoints: the classifier's decision, a
                                   diamond in its colour at its P(careful) then

The plots of the person carry one empty row at the robot's end, and the
robot's plots one at time 0, so every plot spans the whole trial.

Robot part (when a :class:`RobotTrack` is given), sim world frame [m]; posed
from time 0 (its first sample also at time 0) while the person moves; the 3D
streams at 25 Hz (:data:`POSE_PERIOD_S`), the plots at the track's rate::

    /robot/furniture               Boxes3D: the table and the shelf, static, see-through
    /robot/links                   the shapes of the bodies of no group, static sizes
                                   (Capsules3D / Boxes3D / Ellipsoids3D) and their world
                                   poses per row as instance columns
    /robot/<group>                 Transform3D per row: the body the group hangs from (``gripper``: link7)
    /robot/<group>/shapes          the group's shapes in that frame, sent when they move
    /robot/object                  Transform3D per row: the simulated cup's pose
    /robot/object/<shape>[_k]      the object as itself (:class:`ObjectShape`), static
    /robot/object/water            Cylinders3D: the water left in the vessel, when it changes
    /robot/water_surface           Cylinders3D: a thin disc, level in the world, at the water's height
    /robot/spilled                 Points3D: the liquid spheres out of the vessel, from the first spill
    /plots/robot/torque            Scalars, 7 series: joint torques [N m]
    /plots/robot/tilt              Scalars: gripper tilt from upright [deg]

Robot runs alone (:func:`record_robot_runs`, one subtree per run ``<run>``, e.g.
``careful`` and ``not_careful``; each on the ``time`` timeline from its own start
plus its ``time_offset_s``)::

    /<run>/robot/...               as /robot/... above
    /<run>/plots/torque, /<run>/plots/tilt   as /plots/robot/... above

Determinism: the recording id, application id, entity paths, timelines and
every logged value depend only on the inputs, so two writes of the same trial
compare equal with :func:`compare_rrd` (``rerun rrd compare`` finds a NaN
unequal to itself, and the plots' padding rows hold NaN). The bytes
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
    "BLUEPRINT_FILE",
    "CLASSIFIER_COLORS",
    "COLORS",
    "DEFAULT_OBJECT",
    "ObjectShape",
    "POSE_PERIOD_S",
    "RECORDING_NAMESPACE",
    "RobotTrack",
    "Shape",
    "SimTrack",
    "TRIALS_APPLICATION_ID",
    "application_id_for",
    "compare_rrd",
    "rrd_content",
    "read_rrd",
    "record_robot_runs",
    "record_trial",
    "recording_id_for",
    "rerun_cli",
    "pose_samples",
    "trial_blueprint",
    "verify_rrd",
    "write_blueprint",
]

#: The application id of every trial recording (one blueprint, :func:`trial_blueprint`, applies to all).
TRIALS_APPLICATION_ID = "carefulness"
#: File name of the trial blueprint written beside a folder of recordings.
BLUEPRINT_FILE = "trials.rbl"
#: Namespace of the deterministic recording ids (uuid5 of the trial key).
RECORDING_NAMESPACE = uuid.uuid5(uuid.NAMESPACE_URL, "https://carefulness/rrd/trial")

#: RGB colours of the labels (matplotlib tab10 blue / orange) and of a tie.
COLORS: dict[str, tuple[int, int, int]] = {
    "not_careful": (31, 119, 180),
    "careful": (255, 127, 14),
    "tie": (150, 150, 150),
}
#: RGB colour of each classifier: its belief series and its decision markers (not the labels' colours).
CLASSIFIER_COLORS: dict[str, tuple[int, int, int]] = {
    "paper": (148, 103, 189),
    "llr": (44, 160, 44),
    "baseline": (140, 86, 75),
}
_COLOR_NAMES = {"paper": "purple", "llr": "green", "baseline": "brown"}
#: Series colours of the distance and of the measured velocity.
_SERIES_COLORS: dict[str, tuple[int, int, int]] = {
    "x": (60, 60, 60),
    "measured": (60, 60, 60),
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
#: Colour of the water in the cup and of the spilled drops (RGBA).
WATER_COLOR = (40, 120, 230, 150)
#: The robot, the object and the water are drawn at 25 Hz [s between drawn samples]: every second sample of
#: the 50 Hz track (the plots keep every sample). Smooth to the eye at half the size of the 3D streams.
POSE_PERIOD_S = 0.04
#: Poses that moved less than this are not sent again [m, and quaternion components].
_POSE_TOL = 1e-5
#: The same for the shapes of a group (the gripper's fingers in the gripper's frame, which jitter in contact).
_GROUP_TOL = 1e-3

#: One static shape of a robot body: ``(kind, size, offset)`` or
#: ``(kind, size, offset, quat_xyzw)``, in the body frame, MuJoCo conventions:
#: ``"box"`` size = 3 half-extents [m]; ``"sphere"`` size = (radius,) [m];
#: ``"capsule"`` size = (radius, half_length) [m], axis along the local z,
#: centred on ``offset`` [m]; the optional quaternion rotates the shape in the
#: body frame.
Shape = tuple[Any, ...]

#: Object shapes :class:`ObjectShape` draws.
OBJECT_SHAPES = ("cup", "flute", "mug")


@dataclass(frozen=True)
class ObjectShape:
    """How an object (a cup, a glass, a mug) looks: one entry of the config's ``objects:`` table.

    Attributes:
        name: the object's name (the ``<object>`` folder of ``logs/``).
        shape: ``cup`` (a plain cylinder), ``flute`` (a bowl on a stem on a
            foot: a champagne glass) or ``mug`` (a cylinder with a handle).
        color: RGBA 0-255 (alpha < 255 draws it see-through, so the water shows).
        radius: outer radius of the body (cup, mug) or of the bowl (flute) [m].
        height: overall height from the base [m].
        stem_height: flute only: height of the bowl's bottom above the base [m].
        foot_radius: flute only: radius of the foot [m].
        handle: mug only: how far the handle sticks out of the body [m].

    All lengths in metres, in the object's frame: z up, the base at z = 0.
    """

    name: str
    shape: str
    color: tuple[int, int, int, int]
    radius: float
    height: float
    stem_height: float = 0.0
    foot_radius: float = 0.0
    handle: float = 0.0

    def __post_init__(self) -> None:
        if self.shape not in OBJECT_SHAPES:
            raise ValueError(f"object {self.name!r}: shape {self.shape!r} is not one of {', '.join(OBJECT_SHAPES)}")
        if not (self.radius > 0 and self.height > 0):
            raise ValueError(f"object {self.name!r}: radius and height must be positive [m]")
        if self.shape == "flute" and not (0 < self.stem_height < self.height and self.foot_radius > 0):
            raise ValueError(f"object {self.name!r}: a flute needs 0 < stem_height < height and a foot_radius [m]")
        color = tuple(int(c) for c in self.color)
        if len(color) == 3:
            color = (*color, 255)
        if len(color) != 4 or not all(0 <= c <= 255 for c in color):
            raise ValueError(f"object {self.name!r}: color must be 3 or 4 integers in 0..255")
        object.__setattr__(self, "color", color)

    @classmethod
    def from_config(cls, name: str, entry: Mapping[str, Any]) -> ObjectShape:
        """One entry of the config's ``objects:`` table (keys as the attributes, lengths in m)."""
        keys = ("shape", "color", "radius", "height", "stem_height", "foot_radius", "handle")
        return cls(name=name, **{k: entry[k] for k in keys if k in entry})

    @property
    def vessel(self) -> tuple[float, float]:
        """``(bottom, top)`` heights [m] of the part that holds the liquid, above the base."""
        return (self.stem_height, self.height) if self.shape == "flute" else (0.006, self.height)

    def archetypes(self, base_z: float) -> list[Any]:
        """The object's Rerun shapes, its base at ``z = base_z`` of the entity's frame [m]."""
        r, h, rgba = self.radius, self.height, [self.color]
        out: list[Any] = []
        if self.shape == "flute":
            bowl_h = h - self.stem_height
            foot_h = 0.004
            out.append(rr.Cylinders3D(
                lengths=[bowl_h, self.stem_height - foot_h, foot_h], radii=[r, 0.004, self.foot_radius],
                centers=[(0.0, 0.0, base_z + self.stem_height + bowl_h / 2),
                         (0.0, 0.0, base_z + (self.stem_height + foot_h) / 2),
                         (0.0, 0.0, base_z + foot_h / 2)],
                colors=rgba, fill_mode="solid"))
        else:
            out.append(rr.Cylinders3D(lengths=[h], radii=[r], centers=[(0.0, 0.0, base_z + h / 2)], colors=rgba,
                                      fill_mode="solid"))
        if self.shape == "mug" and self.handle > 0:
            # A handle on the +x side: two arms and an upright, as capsules.
            d, z0, z1 = self.handle, base_z + 0.25 * h, base_z + 0.8 * h
            out.append(rr.Capsules3D(
                lengths=[d, d, z1 - z0], radii=[0.005] * 3,
                translations=[(r - 0.002, 0.0, z0), (r - 0.002, 0.0, z1), (r + d, 0.0, z0)],
                quaternions=[(0.0, 0.70710678, 0.0, 0.70710678)] * 2 + [(0.0, 0.0, 0.0, 1.0)],
                colors=rgba, fill_mode="solid"))
        return out


#: What is drawn for an object with no entry in the table: the simulated cup itself.
DEFAULT_OBJECT = ObjectShape(name="cup", shape="cup", color=(220, 40, 40, 110), radius=0.039, height=0.10)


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
        fill: the cup's fill at the start, a fraction of the vessel's height
            in [0, 1] (the simulation's fill level); None or 0 draws no water.
        furniture: static boxes of the scene (the table, the shelf):
            ``(name, centre, half_sizes, rgba)`` with centre and half sizes
            [m, world] and rgba 0-255; drawn see-through under
            ``/robot/furniture``.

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
    fill: float | None = None
    furniture: Sequence[tuple[str, Sequence[float], Sequence[float], Sequence[int]]] = ()

    @classmethod
    def from_track(cls, track: SimTrack, *, time_offset_s: float = 0.0, fill: float | None = None) -> RobotTrack:
        """The recording's view of a simulated run (e.g. ``PickPlaceResult.track``), placed at ``time_offset_s`` [s].

        Copies the fields of the same names (see :class:`SimTrack`); nothing of the simulator is imported.
        ``fill`` is the cup's fill level the run was simulated with (fraction in [0, 1]).
        """
        return cls(
            t=track.t, body_names=track.body_names, body_pos=track.body_pos, body_quat=track.body_quat,
            shapes=track.shapes, cup_pos=track.cup_pos, cup_quat=track.cup_quat, joint_torque=track.joint_torque,
            gripper_tilt_deg=track.gripper_tilt_deg, liquid=track.liquid, time_offset_s=time_offset_s,
            cup_size=tuple(track.cup_size), liquid_radius=track.liquid_radius, fill=fill,
            furniture=tuple(getattr(track, "furniture", ())),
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
        if self.fill is not None and not 0.0 <= float(self.fill) <= 1.0:
            raise ValueError(f"RobotTrack: fill must be in [0, 1], got {self.fill!r}")
        if len(self.shapes) > nb:
            raise ValueError(f"RobotTrack: {len(self.shapes)} shape lists for {nb} bodies")
        boxes = []
        for item in self.furniture:
            try:
                name, centre, half, rgba = item
                centre, half = tuple(float(v) for v in centre), tuple(float(v) for v in half)
                rgba = tuple(int(v) for v in rgba)
            except (TypeError, ValueError):
                raise ValueError(f"RobotTrack: furniture must be (name, centre, half_sizes, rgba), got {item!r}") from None
            if (len(centre) != 3 or len(half) != 3 or len(rgba) not in (3, 4) or not all(np.isfinite(centre))
                    or not all(np.isfinite(h) and h > 0 for h in half) or not all(0 <= c <= 255 for c in rgba)):
                raise ValueError(f"RobotTrack: furniture {name!r}: a finite centre, positive half sizes [m] "
                                 f"and rgba in 0-255, got {item!r}")
            boxes.append((str(name), centre, half, rgba))
        self.furniture = tuple(boxes)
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
    n_steps: int, t_end: float, robot: RobotTrack | None, truth: str, obj: ObjectShape | None = None,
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
        "- path and point: blue = not careful leads, orange = careful leads, grey = tie",
        "- classifiers: " + ", ".join(f"{n} {c}" for n, c in _COLOR_NAMES.items()) + " (series and decision diamonds)",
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
            f"starts at t = {robot.time_offset_s:.3f} s (posed and waiting from t = 0).",
        ]
        shown = obj or DEFAULT_OBJECT
        lines.append(f"Object drawn: {shown.name}, a {shown.shape} of radius {shown.radius:.3f} m and height "
                     f"{shown.height:.3f} m, at the simulated cup's pose.")
    return "\n".join(lines) + "\n"


def _send_scalar(
    rec: rr.RecordingStream, entity: str, index: list[rr.TimeColumn], values: np.ndarray,
    name: str, color: tuple[int, int, int], width: float = 2.0,
) -> None:
    _send_series(rec, entity, index, [values], [name], [color], [width])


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


#: The robot view's camera: across the table from the robot, the table in front, the shelf to its left [m, world].
ROBOT_EYE = rrb.EyeControls3D(kind="Orbital", position=(1.22, -0.62, 0.95), look_target=(0.58, 0.05, 0.55),
                              eye_up=(0.0, 0.0, 1.0))


def trial_blueprint(*, robot: bool = True, classifiers: Sequence[str] = ("paper", "llr", "baseline")) -> rrb.Blueprint:
    """The layout of every trial recording: the 3D views; the person's plots; the robot's plots, events and text.

    One blueprint for all trials (application id :data:`TRIALS_APPLICATION_ID`),
    written once beside the recordings (:func:`write_blueprint`) instead of into
    each file, where it would cost more than the data (about 5 KiB per view).
    The colour keys are in the panels' names, where the colours are; legends
    are hidden where a name already says it, so no legend hides a series or
    a decision marker. Every plot spans the whole trial (its series carry an
    empty row at the other phase's end), so the person's and the robot's
    plots share one time range.
    """
    no_legend = rrb.PlotLegend(visible=False)
    key = ", ".join(f"{n} {_COLOR_NAMES.get(n, n)}" for n in classifiers)
    capture = rrb.Spatial3DView(
        origin="/capture", name="Person: tracked point, capture frame; path blue = not careful leads, "
        "orange = careful leads")
    series = [
        rrb.TimeSeriesView(origin="/plots/x", name="x: distance to target [m] (the person's motion)"),
        rrb.TimeSeriesView(origin="/plots/xdot", name="xdot [m/s]: measured grey, f_careful(x) orange, "
                           "f_not_careful(x) blue", plot_legend=no_legend),
        rrb.TimeSeriesView(origin="/plots/belief", name=f"P(careful): {key}; diamonds = decisions",
                           axis_y=rrb.ScalarAxis(range=(-0.02, 1.02)), plot_legend=no_legend),
    ]
    text = rrb.Tabs(rrb.TextLogView(origin="/log", name="Events"), rrb.TextDocumentView(origin="/info", name="Trial"))
    if not robot:
        root: Any = rrb.Horizontal(rrb.Vertical(capture, text, row_shares=[3, 2]), rrb.Vertical(*series),
                                   column_shares=[2, 3])
    else:
        world = rrb.Spatial3DView(origin="/robot", name="Robot, sim world frame: object, water blue, spilled drops",
                                  eye_controls=ROBOT_EYE)
        robot_plots = rrb.Vertical(
            rrb.TimeSeriesView(origin="/plots/robot/torque", name="joint torques [N m] (the robot, after the motion)"),
            rrb.TimeSeriesView(origin="/plots/robot/tilt", name="gripper tilt from upright [deg] (the robot)"),
            text,
            row_shares=[3, 2, 2],
        )
        root = rrb.Horizontal(rrb.Vertical(capture, world, row_shares=[2, 3]), rrb.Vertical(*series), robot_plots,
                              column_shares=[4, 3, 3])
    _number_blueprint(root, uuid.uuid5(RECORDING_NAMESPACE, f"blueprint/{TRIALS_APPLICATION_ID}/{int(robot)}"))
    return rrb.Blueprint(root, rrb.TimePanel(timeline="time", expanded=True), collapse_panels=True)


def write_blueprint(path: str | Path, *, robot: bool = True) -> Path:
    """Write :func:`trial_blueprint` as a Rerun blueprint file (``.rbl``) at ``path``, atomically; returns the path.

    Open it with the recordings (``rerun results/rrd/p01/*/*/*.rrd results/rrd/p01/trials.rbl``, or
    ``carefulness view``): it applies to every recording of :data:`TRIALS_APPLICATION_ID`.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        trial_blueprint(robot=robot).save(TRIALS_APPLICATION_ID, tmp)
    return path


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


def _changed_rows(values: np.ndarray, tol: float = _POSE_TOL, first: int = 0) -> np.ndarray:
    """Indices of the rows of ``values`` (T, ...) that differ from the last kept row by more than ``tol``.

    Rows ``0..first`` are always kept (row ``first`` is the run's first
    sample when row 0 is its copy at time 0). A viewer shows the latest row
    at or before the time cursor, so a dropped row would have drawn the same
    thing, to within ``tol``.
    """
    flat = values.reshape(values.shape[0], -1)
    keep = list(range(min(first, flat.shape[0] - 1) + 1))
    last = flat[keep[-1]]
    for i in range(keep[-1] + 1, flat.shape[0]):
        row = flat[i]
        if np.any(np.abs(row - last) > tol):
            keep.append(i)
            last = row
    return np.array(keep, dtype=np.int64)


def pose_samples(t: np.ndarray, period: float | None = None) -> np.ndarray:
    """Indices of the samples drawn in 3D: the first of each :data:`POSE_PERIOD_S` interval, and the last sample."""
    period = POSE_PERIOD_S if period is None else period
    if t.size == 0:
        return np.zeros(0, dtype=np.int64)
    _, first = np.unique(np.floor((t - t[0]) / period + 1e-9).astype(np.int64), return_index=True)
    return np.union1d(first, [t.size - 1]).astype(np.int64)


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton products ``a * b`` of xyzw quaternions (broadcasting over leading axes)."""
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw,
                     aw * bw - ax * bx - ay * by - az * bz], axis=-1)


def _rotate_many(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` (..., 3) by xyzw quaternions ``q`` (..., 4), broadcasting."""
    u, w = q[..., :3], q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([-1.0, -1.0, -1.0, 1.0])


def _shape_table(robot: RobotTrack, bodies: Sequence[int]) -> tuple[list[tuple[int, Shape]], dict[str, list[int]]]:
    """The shapes of ``bodies`` as ``(body index, shape)`` and the positions of each kind in that list."""
    shapes = list(robot.shapes) + [[]] * (len(robot.body_names) - len(robot.shapes))
    flat = [(b, s) for b in bodies for s in shapes[b]]
    kinds: dict[str, list[int]] = {}
    for i, (_, s) in enumerate(flat):
        kinds.setdefault(s[0], []).append(i)
    return flat, kinds


def _shape_poses(flat: list[tuple[int, Shape]], pos: np.ndarray, quat: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Poses (T, k, 3) / (T, k, 4) of each shape's centre in the frame ``pos``/``quat`` (T, nb, ...) are given in."""
    body = np.array([b for b, _ in flat], dtype=np.int64)
    offset = np.array([s[2] for _, s in flat], dtype=np.float64)
    local = np.array([s[3] if len(s) == 4 else (0.0, 0.0, 0.0, 1.0) for _, s in flat], dtype=np.float64)
    q = _quat_mul(quat[:, body], local[None])
    p = pos[:, body] + _rotate_many(quat[:, body], np.broadcast_to(offset, (pos.shape[0], *offset.shape)))
    return p, q


def _shape_columns(flat: list[tuple[int, Shape]], kinds: Mapping[str, list[int]], p: np.ndarray, q: np.ndarray,
                   rows: np.ndarray) -> list[Any]:
    """The per-row pose columns of every shape kind (capsules placed by their first end, as Rerun draws them)."""
    cols: list[Any] = []
    n = rows.shape[0]
    for kind, idx in kinds.items():
        pk, qk = p[rows][:, idx], q[rows][:, idx]
        k = len(idx)
        if kind == "capsule":
            half = np.array([float(flat[i][1][1][1]) for i in idx])
            ends = pk - _rotate_many(qk, np.array([0.0, 0.0, 1.0])) * half[None, :, None]
            cols += rr.Capsules3D.columns(translations=ends.reshape(-1, 3), quaternions=qk.reshape(-1, 4)
                                          ).partition([k] * n)
        elif kind == "box":
            cols += rr.Boxes3D.columns(centers=pk.reshape(-1, 3), quaternions=qk.reshape(-1, 4)).partition([k] * n)
        else:
            cols += rr.Ellipsoids3D.columns(centers=pk.reshape(-1, 3), quaternions=qk.reshape(-1, 4)
                                            ).partition([k] * n)
    return cols


def _log_static_shapes(rec: rr.RecordingStream, entity: str, flat: list[tuple[int, Shape]],
                       kinds: Mapping[str, list[int]], color: tuple[int, int, int]) -> None:
    """The sizes and colours of the shapes of an entity, once (their poses are sent per row)."""
    for kind, idx in kinds.items():
        if kind == "capsule":
            arch: Any = rr.Capsules3D.from_fields(
                lengths=[2.0 * float(flat[i][1][1][1]) for i in idx], radii=[float(flat[i][1][1][0]) for i in idx],
                colors=[color], fill_mode="solid")
        elif kind == "box":
            arch = rr.Boxes3D.from_fields(half_sizes=[flat[i][1][1] for i in idx], colors=[color], fill_mode="solid")
        else:
            arch = rr.Ellipsoids3D.from_fields(half_sizes=[(float(flat[i][1][1][0]),) * 3 for i in idx],
                                               colors=[color], fill_mode="solid")
        rec.log(entity, arch, static=True)


def _log_robot(rec: rr.RecordingStream, robot: RobotTrack, *, root: str = "/robot",
               plots: str = "/plots/robot", obj: ObjectShape | None = None) -> None:
    """Robot, object, water and spilled drops under ``root``, torque / tilt series under ``plots``, on ``time``.

    The one function that logs a robot: :func:`record_trial` and
    :func:`record_robot_runs` both use it. When the run starts after time 0
    (``time_offset_s > 0``), its first pose is also sent at time 0, so the
    robot and the object stand ready while the person moves. Bodies named
    ``<group>/<name>`` (the gripper's) are drawn in the frame of the body
    listed just before them (the arm's last link, which joins the group), or
    of the group's first body; their shapes are sent again only when they
    move in that frame (the fingers, while the gripper opens or closes).
    """
    obj = obj or DEFAULT_OBJECT
    offset = float(robot.time_offset_s)
    t = robot.t + offset
    pre = offset > 0.0
    drawn = pose_samples(robot.t)
    times = np.concatenate([[0.0], t[drawn]]) if pre else t[drawn]

    def padded(a: np.ndarray) -> np.ndarray:
        """The drawn samples of a per-sample array, with the first one again at time 0 when the run starts later."""
        a = a[drawn]
        return np.concatenate([a[:1], a], axis=0) if pre else a

    def index(rows: np.ndarray) -> list[rr.TimeColumn]:
        return [rr.TimeColumn("time", duration=times[rows])]

    body_pos, body_quat = padded(robot.body_pos), padded(robot.body_quat)
    n_rows = times.shape[0]
    groups: dict[str, list[int]] = {}
    loose: list[int] = []
    for b, name in enumerate(robot.body_names):
        if "/" in name:
            group = groups.setdefault(name.split("/", 1)[0], [])
            if not group and loose and loose[-1] == b - 1:
                group.append(loose.pop())  # the body the group hangs from (the arm's last link) is its frame
            group.append(b)
        else:
            loose.append(b)
    color = robot.body_color
    if robot.furniture:  # the table and the shelf, see-through so the cup and the arm show behind them
        rec.log(f"{root}/furniture", rr.Boxes3D(
            centers=[b[1] for b in robot.furniture], half_sizes=[b[2] for b in robot.furniture],
            colors=[(*b[3][:3], 110) for b in robot.furniture], labels=[b[0] for b in robot.furniture],
            show_labels=False, fill_mode="solid"), static=True)
    # Bodies of no group: every shape's pose in the world frame, one entity.
    flat, kinds = _shape_table(robot, loose)
    if flat:
        entity = f"{root}/links"
        _log_static_shapes(rec, entity, flat, kinds, color)
        p, q = _shape_poses(flat, body_pos, body_quat)
        rows = _changed_rows(np.concatenate([p, q], axis=2), first=int(pre))
        rec.send_columns(entity, indexes=index(rows), columns=_shape_columns(flat, kinds, p, q, rows))
    # A group: the frame of the body it hangs from (else its first body) per row, its shapes in that frame when
    # they move.
    for group, members in groups.items():
        entity = f"{root}/{rr.escape_entity_path_part(group)}"
        f = members[0]
        rows = _changed_rows(np.concatenate([body_pos[:, f], body_quat[:, f]], axis=1), first=int(pre))
        rec.send_columns(entity, indexes=index(rows), columns=rr.Transform3D.columns(
            translation=body_pos[rows, f], quaternion=body_quat[rows, f]))
        flat, kinds = _shape_table(robot, members)
        if not flat:
            continue
        inv = _quat_conj(body_quat[:, f])[:, None]
        rel_pos = _rotate_many(inv, body_pos - body_pos[:, f:f + 1])
        rel_quat = _quat_mul(np.broadcast_to(inv, body_quat.shape), body_quat)
        _log_static_shapes(rec, f"{entity}/shapes", flat, kinds, color)
        p, q = _shape_poses(flat, rel_pos, rel_quat)
        rows = _changed_rows(np.concatenate([p, q], axis=2), tol=_GROUP_TOL, first=int(pre))
        rec.send_columns(f"{entity}/shapes", indexes=index(rows), columns=_shape_columns(flat, kinds, p, q, rows))

    # The object, drawn as itself at the simulated cup's pose (its base on the cup's base).
    cup_pos, cup_quat = padded(robot.cup_pos), padded(robot.cup_quat)
    cup = f"{root}/object"
    rows = _changed_rows(np.concatenate([cup_pos, cup_quat], axis=1), first=int(pre))
    rec.send_columns(cup, indexes=index(rows), columns=rr.Transform3D.columns(
        translation=cup_pos[rows], quaternion=cup_quat[rows]))
    sim_radius, sim_height = robot.cup_size
    base_z = -0.5 * sim_height
    for k, arch in enumerate(obj.archetypes(base_z)):
        rec.log(f"{cup}/{obj.shape}" if k == 0 else f"{cup}/{obj.shape}_{k}", arch, static=True)

    # The water: what is left in the vessel (a blue cylinder), its surface (level in the world), the drops out.
    if robot.liquid is not None and robot.fill:
        liquid = padded(robot.liquid)
        n_p = liquid.shape[1]
        local = _rotate_many(_quat_conj(cup_quat)[:, None], liquid - cup_pos[:, None])
        margin = float(robot.liquid_radius or 0.0)
        inside = ((np.hypot(local[..., 0], local[..., 1]) <= sim_radius + margin)
                  & (np.abs(local[..., 2]) <= 0.5 * sim_height + margin))
        left = inside.sum(axis=1) / max(n_p, 1)
        bottom, top = obj.vessel
        level = bottom + float(robot.fill) * left * (top - bottom)
        water_r = 0.92 * obj.radius
        rows = _changed_rows(level[:, None], tol=1e-4)
        depth = np.maximum(level[rows] - bottom, 1e-4)
        k = rows.shape[0]
        rec.send_columns(f"{cup}/water", indexes=index(rows), columns=rr.Cylinders3D.columns(
            lengths=depth, centers=np.stack([np.zeros_like(depth), np.zeros_like(depth),
                                             base_z + bottom + depth / 2], axis=1),
            radii=np.full(k, water_r), colors=np.tile(WATER_COLOR, (k, 1)), fill_mode=["solid"] * k))
        # The surface stays level in the world while the vessel tilts: a thin disc at the water's height.
        surf_pos = cup_pos + _rotate_many(cup_quat, np.stack(
            [np.zeros(n_rows), np.zeros(n_rows), base_z + level], axis=1))
        surf = np.concatenate([surf_pos, np.where(left[:, None] > 0, 0.0, 1.0)], axis=1)
        rows = _changed_rows(surf, tol=5e-4)
        shown = left[rows] > 0
        k = rows.shape[0]
        rec.send_columns(f"{root}/water_surface", indexes=index(rows), columns=rr.Cylinders3D.columns(
            centers=surf_pos[rows], radii=np.where(shown, water_r, 0.0), lengths=np.full(k, 0.002),
            colors=np.tile((90, 170, 255, 200), (k, 1)), fill_mode=["solid"] * k))
        # Spilled drops: the liquid spheres out of the vessel, from the first spill on.
        out = ~inside
        if out.any():
            first = int(np.flatnonzero(out.any(axis=1))[0])
            drops = [liquid[i][out[i]] for i in range(first, n_rows)]
            sizes = [d.shape[0] for d in drops]
            rows = np.arange(first, n_rows)
            n_out = sum(sizes)
            rec.send_columns(f"{root}/spilled", indexes=index(rows), columns=rr.Points3D.columns(
                positions=np.concatenate(drops, axis=0) if n_out else np.zeros((0, 3)),
                radii=np.full(n_out, float(robot.liquid_radius or 0.005)),
                colors=np.tile(WATER_COLOR[:3], (n_out, 1))).partition(sizes))

    robot_index = [rr.TimeColumn("time", duration=np.append(t, 0.0) if pre else t)]
    tab10 = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189),
             (140, 86, 75), (227, 119, 194)]
    rec.log(f"{plots}/torque", rr.SeriesLines(colors=tab10, names=[f"tau_{j + 1}" for j in range(7)]),
            static=True)
    rec.send_columns(
        f"{plots}/torque", indexes=robot_index,
        columns=rr.Scalars.columns(scalars=robot.joint_torque.reshape(-1)).partition(
            [7] * robot.t.shape[0] + [0] * int(pre)),
    )
    _send_scalar(rec, f"{plots}/tilt", robot_index, robot.gripper_tilt_deg, "gripper tilt [deg]", (80, 80, 80))


def _send_series(
    rec: rr.RecordingStream, entity: str, index: list[rr.TimeColumn], values: Sequence[np.ndarray],
    names: Sequence[str], colors: Sequence[tuple[int, int, int]], widths: Sequence[float] | None = None,
) -> None:
    """Several series of one plot as one entity (one row per step holding every series' value).

    ``index`` may be one row longer than the values: that last row (the
    other phase's end, or time 0) holds no value, so the plot spans the whole
    trial without drawing anything there.
    """
    widths = list(widths) if widths is not None else [2.0] * len(values)
    rec.log(entity, rr.SeriesLines(colors=list(colors), names=list(names), widths=widths), static=True)
    stacked = np.stack([np.asarray(v, np.float64) for v in values], axis=1)
    sizes = [len(values)] * stacked.shape[0]
    if len(sizes) != len(index[0].times):  # a padding row, empty, at the other phase's end
        sizes.append(0)
    rec.send_columns(entity, indexes=index, columns=rr.Scalars.columns(scalars=stacked.reshape(-1)).partition(sizes))


def _new_stream(application_id: str, recording_id: str) -> rr.RecordingStream:
    """A recording stream without properties or a log-time timeline, once the earlier ones are released.

    Rerun keeps two threads and about 1 MiB for every ``RecordingStream``
    until it sweeps the dropped ones, which ``rr.init`` does and a bare
    ``RecordingStream`` does not: a process writing 200 recordings held 400
    idle threads and 100 to 200 MiB more. Sweeping first (what ``rr.init``
    calls) keeps a robot job flat however many trials it records.
    """
    from rerun import bindings

    bindings.flush_and_cleanup_orphaned_recordings()
    rec = rr.RecordingStream(application_id, recording_id=recording_id, send_properties=False)
    rec.set_log_time_enabled(False)
    return rec


def record_trial(
    path: str | Path,
    *,
    trial_key: str,
    steps: pl.DataFrame,
    decisions: Mapping[str, Mapping[str, Any]],
    synthetic: bool,
    title: str | None = None,
    robot: RobotTrack | None = None,
    obj: ObjectShape | None = None,
    embed_blueprint: bool = False,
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
            decision (time from ``decision_time_s``, else from the step's ``t``),
            in the classifier's colour, at its P(careful) then.
        synthetic: the trial comes from the synthetic demo cohort; a visible
            note says so (``/info`` and ``/log``).
        title: recording name and heading of ``/info`` (default: the key).
        robot: optional simulated robot run, logged under ``/robot``.
        obj: how the handled object looks (the config's ``objects:`` entry);
            default a see-through cylinder of the simulated cup's size.
        embed_blueprint: also put :func:`trial_blueprint` into the file
            (about 60 KiB more); by default it is written once per folder
            (:func:`write_blueprint`) and given to the viewer with the files.

    Raises:
        ValueError: a required column is missing or the frame is empty.
    """
    missing = [c for c in _REQUIRED_COLUMNS if c not in steps.columns]
    if missing:
        raise ValueError(f"record_trial({trial_key}): steps lacks columns {missing}")
    if steps.height == 0:
        raise ValueError(f"record_trial({trial_key}): steps is empty")

    # Every numeric column the recording reads, as float64 with NaN for null, converted in one pass.
    numeric = steps.select(pl.col(c).cast(pl.Float64).fill_null(np.nan) for c in steps.columns
                           if steps.schema[c].is_numeric() and c != "step")

    def col(name: str) -> np.ndarray:
        return numeric.get_column(name).to_numpy()

    step = steps.get_column("step").cast(pl.Int64).to_numpy()
    t = col("t")
    pos = np.stack([col("px"), col("py"), col("pz")], axis=1)
    b_nc, b_c = col("b_not_careful"), col("b_careful")
    lead = _leader(np.nan_to_num(b_nc, nan=0.5), np.nan_to_num(b_c, nan=0.5))
    index = [rr.TimeColumn("time", duration=t), rr.TimeColumn("frame", sequence=step)]
    present = [name for name, c in _CLASSIFIER_COLUMNS.items() if c in steps.columns]
    t_motion = float(np.nanmax(t))
    t_end = max(t_motion, float(robot.t[-1] + robot.time_offset_s) if robot is not None and robot.t.size else 0.0)

    with atomic_path(path) as tmp:
        rec = _new_stream(TRIALS_APPLICATION_ID, recording_id_for(trial_key))
        rec.save(tmp, default_blueprint=trial_blueprint(robot=robot is not None) if embed_blueprint else None)
        rec.send_recording_name(title or trial_key)

        rec.log("/info", rr.TextDocument(
            _info_markdown(trial_key, title, synthetic, decisions, steps.height, t_motion, robot,
                           truth=str(steps["label"][0]) if "label" in steps.columns and steps["label"][0] else "none",
                           obj=obj),
            media_type=rr.MediaType.MARKDOWN,
        ), static=True)

        # 3D: static path coloured by leader, plus the moving point.
        strips, strip_colors = _path_strips(pos, lead)
        if strips:
            rec.log("/capture/path", rr.LineStrips3D(strips, colors=strip_colors, radii=[0.002]), static=True)
        finite = np.isfinite(pos).all(axis=1)
        if finite.any():
            sel = [rr.TimeColumn("time", duration=t[finite]), rr.TimeColumn("frame", sequence=step[finite])]
            rec.send_columns("/capture/point", indexes=sel, columns=rr.Points3D.columns(
                positions=pos[finite], colors=_leader_colors(lead[finite]), radii=np.full(int(finite.sum()), 0.01)))

        # Time series: one entity per plot, all its series in one row per step (+ a NaN row at the trial's end).
        # (on the time timeline only: the frame timeline is on the point, the events and the decisions)
        index = [rr.TimeColumn("time", duration=np.append(t, t_end) if t_end > t_motion else t)]
        _send_scalar(rec, "/plots/x", index, col("x"), "x [m]", _SERIES_COLORS["x"])
        _send_series(rec, "/plots/xdot", index, [col("xdot"), col("f_careful"), col("f_not_careful")],
                     ["xdot measured", "f_careful(x)", "f_not_careful(x)"],
                     [_SERIES_COLORS["measured"], COLORS["careful"], COLORS["not_careful"]], [2.5, 2.0, 2.0])
        _send_series(rec, "/plots/belief", index, [col(_CLASSIFIER_COLUMNS[n]) for n in present],
                     [f"{n} P(careful)" for n in present], [CLASSIFIER_COLORS[n] for n in present])

        # Decisions: a marker per classifier (its colour, at its P(careful)) and a text log entry.
        log_t: list[float] = []
        log_step: list[int] = []
        log_text: list[str] = []
        log_level: list[str] = []
        if synthetic:
            log_t.append(float(np.nanmin(t)))
            log_step.append(int(step[0]))
            log_text.append("Synthetic data: this trial is from the synthetic demo cohort.")
            log_level.append("WARN")
        marks: list[tuple[float, int, str, float, str]] = []
        for name in sorted(decisions):
            d = decisions[name]
            row, time = _decision_row(step, t, d)
            label = str(d.get("label", ""))
            if time is None:
                log_t.append(t_motion)
                log_step.append(int(step[-1]))
                log_text.append(f"{name}: no decision before the motion ended; final label {label}")
                log_level.append("INFO")
                continue
            frame = int(d["decision_step"])
            column = _CLASSIFIER_COLUMNS.get(name)
            value = float(col(column)[row]) if row is not None and column in steps.columns else None
            log_t.append(time)
            log_step.append(frame)
            log_text.append(f"{name} decides {label} at step {frame} (t = {time:.3f} s)"
                            + ("" if value is None else f", P(careful) = {value:.2f}"))
            log_level.append("INFO")
            if value is not None:
                marks.append((time, frame, name, value, label))
        for time, frame, name, value, label in marks:
            # One chunk per decision: its marker, in the classifier's colour, at its P(careful), and its name.
            rec.send_columns(
                f"/plots/belief/decision/{rr.escape_entity_path_part(name)}",
                indexes=[rr.TimeColumn("time", duration=[time]), rr.TimeColumn("frame", sequence=[frame])],
                columns=[*rr.Scalars.columns(scalars=[value]),
                         *rr.SeriesPoints.columns(colors=[CLASSIFIER_COLORS.get(name, COLORS["tie"])],
                                                  markers=["diamond"], marker_sizes=[7.0],
                                                  names=[f"{name} decides {label} (P(careful) {value:.2f})"])])
        if robot is not None:
            log_t.append(float(robot.time_offset_s))
            log_step.append(int(step[-1]))
            log_text.append(f"the motion has ended: the robot starts (t = {robot.time_offset_s:.3f} s)")
            log_level.append("INFO")
        if log_t:
            order = np.argsort(np.array(log_t), kind="stable")
            rec.send_columns(
                "/log",
                indexes=[rr.TimeColumn("time", duration=np.array(log_t)[order]),
                         rr.TimeColumn("frame", sequence=np.array(log_step, dtype=np.int64)[order])],
                columns=rr.TextLog.columns(text=[log_text[i] for i in order], level=[log_level[i] for i in order]),
            )

        if robot is not None:
            _log_robot(rec, robot, obj=obj)

        rec.flush()
        rec.disconnect()


def _robot_runs_blueprint(application_id: str, names: Sequence[str]) -> rrb.Blueprint:
    columns = [
        rrb.Vertical(
            rrb.Spatial3DView(origin=f"/{name}/robot", name=f"{name} (sim world frame)", eye_controls=ROBOT_EYE),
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
        rec = _new_stream(application_id, recording_id_for(application_id))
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

    return _chunks(RrdReader(str(path)))


def _chunks(reader: Any) -> list[tuple[str, Any]]:
    """The chunks of an open ``rerun.chunk.RrdReader``'s recording store as ``(entity_path, RecordBatch)``."""
    return [(chunk.entity_path, chunk.to_record_batch()) for chunk in reader.store().stream()]


def rrd_content(path: str | Path) -> tuple[tuple[str, str, str], list[tuple[str, str]]]:
    """What two writes of the same trial share: ``((application id, recording id, store kind), chunks)``.

    ``chunks``: per chunk of the recording store, ``(entity path, every
    column but the row ids, as text)``, sorted. Row ids and chunk ids (Rerun's
    time stamps) are left out; values are compared exactly, and a NaN equals a
    NaN (the plots' padding rows hold NaN, which ``rerun rrd compare`` finds
    unequal to itself).
    """
    from rerun.chunk import RrdReader

    reader = RrdReader(str(path))
    (rec,) = reader.recordings()
    chunks = []
    for entity, batch in _chunks(reader):  # the file read once, for its ids and its chunks
        cols = [(name, col.to_pylist()) for name, col in zip(batch.schema.names, batch.columns)
                if name != "rerun.controls.RowId"]
        chunks.append((entity, repr(cols)))
    return (rec.application_id, rec.recording_id, str(rec.kind)), sorted(chunks)


def compare_rrd(a: str | Path, b: str | Path) -> bool:
    """True if two ``.rrd`` files hold the same recording: the same ids and the same chunks in any order
    (:func:`rrd_content`)."""
    return rrd_content(a) == rrd_content(b)
