"""The tool's reference motions (x_d, xd_d, xdd_d) and the pick-and-place sequence.

A :class:`Trajectory` is a list of :class:`Move` s played back to back; each
moves the tool's position along a minimum-jerk (quintic) profile between two
points [m] in a duration [s] that depends on the handling mode
(``ModeParams.duration_scale``: careful is slower), and holds a gripper
command (0 open to 255 closed). The orientation reference is constant (the
upright grasp orientation); the controller uses it only in modes, or moves,
that hold the orientation. :class:`TaskParams` (timing and geometry) comes
from ``robot.task`` of ``workflow/config.yaml`` (:meth:`TaskParams.from_config`).

World frame of the scene, SI units (m, s). No I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from carefulness.errors import ConfigError, RobotModelError
from carefulness.robot.modes import ModeParams, section_values
from carefulness.robot.qp.controller import TaskTarget

__all__ = ["Move", "TaskParams", "Trajectory", "min_jerk", "pick_and_place", "point_to_point"]


def min_jerk(p0: np.ndarray, p1: np.ndarray, duration: float, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Minimum-jerk position [m], velocity [m/s], acceleration [m/s^2] at time ``t`` [s] (clamped to [0, T])."""
    if duration <= 0:
        return np.asarray(p1, float), np.zeros(3), np.zeros(3)
    s = min(max(t / duration, 0.0), 1.0)
    d = np.asarray(p1, float) - np.asarray(p0, float)
    pos = 10 * s**3 - 15 * s**4 + 6 * s**5
    vel = (30 * s**2 - 60 * s**3 + 30 * s**4) / duration
    acc = (60 * s - 180 * s**2 + 120 * s**3) / duration**2
    return p0 + pos * d, vel * d, acc * d


@dataclass(frozen=True)
class TaskParams:
    """Timing and geometry of the pick and place (SI units); the mode scales durations.

    ``mean_speed`` [m/s] sets a move's base duration from its length, never
    below ``min_duration`` [s]; ``grip_time`` [s] is the pause while the gripper
    closes or opens; ``grasp_height`` [m] is the grasp point above the cup's
    base; ``approach_offset`` [m] is the stand-off behind the cup along -x;
    ``lift`` [m] the lifting height; ``place_clearance`` [m] the height above the
    place at which the gripper opens; ``reorient_time`` [s] the pause above the
    place (tool held still, grasp orientation required) that brings the cup
    upright again before it is lowered; ``fine_speed`` [m/s] the slower mean
    speed of the move in around the cup (a fast move in lets the closing
    fingers push the cup forward).

    In the side grasp the wrist is level with the grasp point, and the coarse
    collision cover of the arm (a 6 cm sphere at the flange) reaches 6 cm
    below it: ``grasp_height`` 0.08 keeps every collision sphere of the arm
    at least 4.7 mm above the table over the pick grid, in both modes, full
    or empty (measured with ``mj_geomDistance``). At 0.075 the far row of the
    grid (cup 5 cm further from the robot) left 1.5 mm and ``link6`` grazed
    the table there; at 0.055 the wrist pressed on the table with 200 to
    440 N in 6 of the 9 positions. ``reorient_time`` 0.4 lets the not-careful
    mode's free orientation come back upright before the cup is lowered
    (with 0.2 the gripper opened tilted by up to 9 degrees and dragged the
    empty cup over as it withdrew).

    The workflow reads them from ``robot.task`` (:meth:`from_config`); the
    defaults are the same values, for tests and benchmarks (a test checks
    they equal ``workflow/config.yaml``). They give a human-speed pick and
    place (the cup 0.45 m from the table to the shelf, the tool starting at
    the ready pose): about 3.7 s not careful (``duration_scale`` 1.0), 4.9 s
    careful (``duration_scale`` 1.4); the Robotiq 2F-85 closes the few
    millimetres onto the cup well within ``grip_time``.
    """

    mean_speed: float = 0.5
    min_duration: float = 0.3
    grip_time: float = 0.25
    grasp_height: float = 0.08
    approach_offset: float = 0.14
    lift: float = 0.10
    place_clearance: float = 0.004
    reorient_time: float = 0.4
    fine_speed: float = 0.25

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not math.isfinite(v) or v < 0 or (f.name in ("mean_speed", "fine_speed") and v == 0):
                kind = "positive" if f.name in ("mean_speed", "fine_speed") else "non-negative"
                raise RobotModelError(f"TaskParams.{f.name} must be a finite {kind} number, got {v!r}")

    @classmethod
    def from_config(cls, robot_cfg: Mapping[str, Any]) -> TaskParams:
        """The task parameters of the config's ``robot`` section (its ``task`` mapping, every field).

        Raises :class:`carefulness.errors.ConfigError` naming the key when one
        is missing, unknown or not a number in range.
        """
        if not isinstance(robot_cfg, Mapping) or "task" not in robot_cfg:
            raise ConfigError("config key 'robot.task' is missing (see workflow/config.yaml)")
        values = section_values(cls, robot_cfg["task"], "robot.task")
        try:
            return cls(**values)
        except RobotModelError as exc:
            raise ConfigError(f"robot.task: {exc.reason}") from None

    def duration(self, distance: float, mode: ModeParams) -> float:
        """Duration [s] of a move of ``distance`` [m] in ``mode``."""
        return max(self.min_duration, distance / self.mean_speed) * mode.duration_scale


@dataclass(frozen=True)
class Move:
    """One straight minimum-jerk move of the tool from ``start`` to ``end`` [m] in ``duration`` [s],
    with the gripper command ``gripper`` (0 open, 255 closed) held throughout.
    ``orientation_required`` False lets a mode that leaves the orientation free do so here."""

    name: str
    start: np.ndarray
    end: np.ndarray
    duration: float
    gripper: float
    orientation_required: bool = True


class Trajectory:
    """Moves played back to back, with a constant orientation reference ``rot`` (3, 3)."""

    def __init__(self, moves: list[Move], rot: np.ndarray) -> None:
        if not moves:
            raise RobotModelError("a trajectory needs at least one move")
        self.moves = moves
        self.rot = np.asarray(rot, float)
        self._t0 = np.cumsum([0.0] + [s.duration for s in moves])

    @property
    def duration(self) -> float:
        """Total duration [s]."""
        return float(self._t0[-1])

    def move_at(self, t: float) -> int:
        """Index of the move active at time ``t`` [s] (the last one after the end)."""
        i = int(np.searchsorted(self._t0, t, side="right")) - 1
        return min(max(i, 0), len(self.moves) - 1)

    def sample(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The references at many times at once (vectorised :meth:`__call__`, same numbers up to
        rounding): ``pos``, ``vel``, ``acc`` (n, 3) [m, m/s, m/s^2] and the move index (n,)."""
        times = np.asarray(times, float)
        idx = np.clip(np.searchsorted(self._t0, times, side="right") - 1, 0, len(self.moves) - 1)
        pos, vel, acc = np.empty((times.size, 3)), np.empty((times.size, 3)), np.empty((times.size, 3))
        for i, s in enumerate(self.moves):
            sel = idx == i
            if not sel.any():
                continue
            p0, p1 = np.asarray(s.start, float), np.asarray(s.end, float)
            if s.duration <= 0:
                pos[sel], vel[sel], acc[sel] = p1, 0.0, 0.0
                continue
            u = np.clip((times[sel] - self._t0[i]) / s.duration, 0.0, 1.0)[:, None]
            d = p1 - p0
            pos[sel] = p0 + (10 * u**3 - 15 * u**4 + 6 * u**5) * d
            vel[sel] = (30 * u**2 - 60 * u**3 + 30 * u**4) / s.duration * d
            acc[sel] = (60 * u - 180 * u**2 + 120 * u**3) / s.duration**2 * d
        return pos, vel, acc, idx

    def __call__(self, t: float) -> tuple[TaskTarget, float, str]:
        """The tool target, gripper command and move name at time ``t`` [s]."""
        i = self.move_at(t)
        s = self.moves[i]
        p, v, a = min_jerk(s.start, s.end, s.duration, t - self._t0[i])
        target = TaskTarget(pos=p, vel=v, acc=a, rot=self.rot, orientation_required=s.orientation_required)
        return target, s.gripper, s.name


def point_to_point(
    start: np.ndarray, goal: np.ndarray, rot: np.ndarray, mode: ModeParams, params: TaskParams | None = None,
    gripper: float = 0.0,
) -> Trajectory:
    """A single minimum-jerk move from ``start`` to ``goal`` [m], timed by the mode."""
    params = params or TaskParams()
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    T = params.duration(float(np.linalg.norm(goal - start)), mode)
    return Trajectory([Move("move", start, goal, T, gripper, orientation_required=False)], rot)


def pick_and_place(
    start: np.ndarray,
    cup_pos: np.ndarray,
    place_pos: np.ndarray,
    rot: np.ndarray,
    mode: ModeParams,
    params: TaskParams | None = None,
    *,
    open_cmd: float = 0.0,
    close_cmd: float = 255.0,
) -> Trajectory:
    """The side-grasp pick and place: approach behind the cup, move in, close, lift, move above
    the place (the only move whose orientation a mode may leave free), reorient (pause until
    the cup is upright), descend, open, retreat. ``cup_pos`` / ``place_pos`` [m] are base-centre points."""
    p = params or TaskParams()
    up = np.array([0.0, 0.0, 1.0])
    back = np.array([-p.approach_offset, 0.0, 0.0])
    grasp = np.asarray(cup_pos, float) + p.grasp_height * up
    place = np.asarray(place_pos, float) + (p.grasp_height + p.place_clearance) * up
    waypoints = [
        ("approach", grasp + back, open_cmd),
        ("move_in", grasp, open_cmd),
        ("close", grasp, close_cmd),
        ("lift", grasp + p.lift * up, close_cmd),
        ("transfer", place + p.lift * up, close_cmd),
        ("reorient", place + p.lift * up, close_cmd),
        ("descend", place, close_cmd),
        ("open", place, open_cmd),
        ("retreat", place + back, open_cmd),
    ]
    moves: list[Move] = []
    here = np.asarray(start, float)
    for name, there, cmd in waypoints:
        if name in ("close", "open"):
            T = p.grip_time
        elif name == "reorient":
            T = p.reorient_time
        elif name == "move_in":
            T = max(p.min_duration, float(np.linalg.norm(there - here)) / p.fine_speed) * mode.duration_scale
        else:
            T = p.duration(float(np.linalg.norm(there - here)), mode)
        # Only the transport is left to the mode; grasping, lifting, lowering and releasing need
        # the grasp orientation.
        moves.append(Move(name, here, there, T, cmd, orientation_required=name != "transfer"))
        here = there
    return Trajectory(moves, rot)
