"""One simulated pick and place of the cup, as data: :func:`simulate_pick_place`.

:func:`simulate_pick_place` builds the workcell (optionally with the liquid
proxy in the cup), runs the QP controller (:mod:`carefulness.robot.qp`) in
MuJoCo physics (a physics step every :data:`~carefulness.robot.model.TIMESTEP`, 2.5 ms, and a
QP every :data:`~carefulness.robot.model.CONTROL_PERIOD`, 5 ms) along the pick-and-place trajectory of the requested
mode and returns a :class:`PickPlaceResult`: outcome (cup error at the place,
tilt, spilled fraction), timing, controller statistics and a sampled
:class:`PickPlaceTrack` of the bodies (plain arrays; turn it into a recording
with ``carefulness.record.RobotTrack.from_track``). It is deterministic: the
same inputs give identical floats (MuJoCo and ProxSuite run single-threaded;
nothing random is used). :func:`demo_runs` is the robot demo: one careful and
one not-careful pick and place of a full cup.

SI units (m, s, rad; tilts in degrees), world frame of the simulation
(:mod:`carefulness.robot.scene`). No file I/O, nothing of Rerun.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from carefulness.errors import RobotModelError
from carefulness.robot.cup import CUP, CUP_BODY
from carefulness.robot.dynamics import ArmDynamics
from carefulness.robot.liquid import LiquidParams, liquid_body_ids, spilled_mask
from carefulness.robot.model import CONTROL_PERIOD, TIMESTEP, check_timestep
from carefulness.robot.modes import MODE_NAMES, ModeParams
from carefulness.robot.qp.controller import QPController, TaskTarget
from carefulness.robot.scene import (
    DEFAULT_CUP_POS,
    DEFAULT_PLACE_POS,
    GRASP_ROT,
    GRIPPER_PREFIX,
    TOOL_UP,
    Scene,
    build_scene,
    tilt_deg,
    upright_tilt_deg,
)
from carefulness.robot.trajectory import TaskParams, pick_and_place

__all__ = [
    "FILL_LEVELS", "RECORD_PERIOD", "REST_ANGULAR_SPEED", "REST_HOLD_S", "REST_SPEED", "SETTLE_AFTER_S", "PickPlaceResult", "PickPlaceTrack", "clear_cache", "demo_runs",
    "period_steps", "record_steps", "simulate_pick_place", "timing_from_config",
]

#: Default sampling period [s] of the track and of the sampled outcomes (the config's ``robot.record_period``).
RECORD_PERIOD = 0.02
#: Fill level per condition (fraction of the cup's inner height).
FILL_LEVELS: dict[str, float] = {"empty": 0.0, "half": 0.5, "full": 0.9}
#: Time [s] simulated at most after the end of the task so the released cup comes to rest ...
SETTLE_AFTER_S = 0.3
#: ... the run ends at the task's end, or later, once the released cup has been at rest this long [s].
REST_HOLD_S = 0.05
#: The released cup is at rest below this speed of its origin [m/s] ...
REST_SPEED = 0.005
#: ... and this angular speed [rad/s].
REST_ANGULAR_SPEED = 0.05


@dataclass(eq=False)
class PickPlaceTrack:
    """The run sampled every ``record_every`` physics steps (plain arrays, world frame).

    ``t`` (T,) [s] sim time after each sampled step; ``body_names`` (nb) the
    arm's links and the gripper's bodies; ``body_pos`` (T, nb, 3) [m];
    ``body_quat`` (T, nb, 4) xyzw; ``shapes`` per body: ``(kind, size,
    offset, quat_xyzw)`` in the body frame (``box`` half-extents, ``sphere``
    radius, ``capsule`` (radius, half-length) along the local z [m]; gripper
    meshes as their bounding boxes); ``cup_pos`` (T, 3) [m] the cup's
    *centre* (half its height above its base), ``cup_quat`` (T, 4) xyzw;
    ``liquid`` (T, n, 3) [m] sphere centres or None (no liquid);
    ``joint_torque`` (T, 7) [N m]; ``gripper_tilt_deg`` (T,) [deg];
    ``qp_time_us`` (T,) [us] (wall clock, not reproducible); ``move`` (T,)
    the trajectory's move names; ``cup_size`` (outer radius, height) [m];
    ``liquid_radius`` [m] of the liquid spheres; ``furniture``: the table and
    the shelf as ``(name, centre, half-extents, rgba 0-255)`` boxes [m, world].

    The field names match :class:`carefulness.record.RobotTrack`, which is
    built from it with ``RobotTrack.from_track``.
    """

    t: np.ndarray
    body_names: list[str]
    body_pos: np.ndarray
    body_quat: np.ndarray
    shapes: list[list[tuple[Any, ...]]]
    cup_pos: np.ndarray
    cup_quat: np.ndarray
    liquid: np.ndarray | None
    joint_torque: np.ndarray
    gripper_tilt_deg: np.ndarray
    qp_time_us: np.ndarray
    move: list[str]
    cup_size: tuple[float, float] = (CUP.outer_radius, CUP.height)
    liquid_radius: float = LiquidParams().radius
    furniture: list[tuple[str, tuple[float, ...], tuple[float, ...], tuple[int, ...]]] = field(default_factory=list)


@dataclass(eq=False)
class PickPlaceResult:
    """Outcome of one simulated pick and place (SI units).

    ``completion_time_s``: measured in the simulation, the first time [s]
    from which the cup is released (no contact with the gripper) and at rest
    (:data:`REST_SPEED`, :data:`REST_ANGULAR_SPEED`) until the simulation
    ends, after the gripper started opening (the simulated end of the run when
    it never is; ``cup_settled`` says which); ``planned_duration_s``: the
    trajectory's duration (approach to retreat), a constant per mode and
    place; ``release_time_s``: when the gripper starts opening at the place;
    ``cup_error_m``: distance of the cup's base centre from the place point at
    the end; ``cup_final_tilt_deg`` / ``peak_cup_tilt_deg``: tilt of the cup's
    axis from vertical at the end / the largest while carried;
    ``peak_cup_acc_m_s2``: the largest cup acceleration while carried (from
    velocity differences over ``record_every`` steps); ``spilled_fraction``,
    ``n_spilled``, ``n_spheres``: the liquid proxy; ``qp_median_us`` /
    ``qp_p99_us``: QP time per control step (wall clock, so not
    reproducible), ``qp_iterations_mean`` / ``qp_iterations_max``: ProxSuite
    iterations per control step (reproducible), ``control_median_us`` /
    ``control_p99_us``: whole control step (Pinocchio + QP);
    ``physics_median_us`` / ``physics_p99_us``: one ``mj_step`` of the same run (the in-run baseline);
    ``n_fallbacks``; ``qp_proxsuite_steps``: control steps whose QP went to
    ProxSuite (the others were solved by the box-constrained relaxation, see
    :mod:`carefulness.robot.qp.controller`);
    ``torque_violations``: control steps with a commanded
    ``|tau| > tau_max`` (0 by construction); ``env_contact_steps``: sampled
    steps (every ``record_every``) in which a link of the arm or the gripper
    touches the table, the shelf or the floor (the task is laid out so that
    it never does: a robot pressing on the furniture is a failed run, not a
    careful one); ``wall_time_s``: wall-clock time
    of the run's stepping loop; ``n_steps``: physics steps, ``n_control_steps``: control steps (one every
    ``control_period``); ``controller_time_s``: the sum of the control
    steps' wall time (Pinocchio + QP) and ``physics_time_s``: the sum of the
    ``mj_step`` wall time (the rest of ``wall_time_s`` is the loop's own
    bookkeeping and recording); ``track``: the sampled run (None when not
    asked for); ``cup_final_pos`` (3,) [m] the cup's base centre at the end.
    """

    mode: str
    fill_fraction: float
    completion_time_s: float
    planned_duration_s: float
    cup_settled: bool
    release_time_s: float
    cup_error_m: float
    cup_final_tilt_deg: float
    peak_cup_tilt_deg: float
    peak_gripper_tilt_deg: float
    peak_cup_acc_m_s2: float
    spilled_fraction: float
    n_spilled: int
    n_spheres: int
    qp_median_us: float
    qp_p99_us: float
    qp_iterations_mean: float
    qp_iterations_max: int
    control_median_us: float
    control_p99_us: float
    physics_median_us: float
    physics_p99_us: float
    n_fallbacks: int
    torque_violations: int
    n_steps: int
    wall_time_s: float
    cup_final_pos: np.ndarray = field(default_factory=lambda: np.zeros(3))
    track: PickPlaceTrack | None = None
    controller_time_s: float = 0.0
    physics_time_s: float = 0.0
    qp_proxsuite_steps: int = 0
    env_contact_steps: int = 0
    n_control_steps: int = 0

    @property
    def placed(self) -> bool:
        """The cup stands at the place point (within 3 cm, upright within 10 degrees)."""
        return self.cup_error_m < 0.03 and self.cup_final_tilt_deg < 10.0

    def summary(self) -> dict[str, float | int | str | bool]:
        """The scalar outcome as a dict (no track)."""
        out = {k: v for k, v in self.__dict__.items() if k not in ("track", "cup_final_pos")}
        out["placed"] = self.placed
        return out


def _quat_xyzw(wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo's wxyz quaternions (..., 4) as xyzw (Rerun's order)."""
    return np.concatenate([wxyz[..., 1:], wxyz[..., :1]], axis=-1)


def _body_shapes(model: mujoco.MjModel, body: int) -> list[tuple[Any, ...]]:
    """Visual shapes of one body in its frame (arm capsules; gripper meshes as bounding boxes)."""
    out: list[tuple[Any, ...]] = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != body:
            continue
        typ = model.geom_type[g]
        group = model.geom_group[g]
        pos = model.geom_pos[g].copy()
        quat = _quat_xyzw(model.geom_quat[g])
        size = model.geom_size[g]
        if typ == mujoco.mjtGeom.mjGEOM_CAPSULE and group == 2:
            out.append(("capsule", (float(size[0]), float(size[1])), tuple(pos), tuple(quat)))
        elif typ == mujoco.mjtGeom.mjGEOM_MESH and model.geom_contype[g] == 0:
            aabb = model.geom_aabb[g]  # (centre, half-size) in the geom frame
            R = np.zeros(9)
            mujoco.mju_quat2Mat(R, model.geom_quat[g])
            centre = pos + R.reshape(3, 3) @ aabb[:3]
            out.append(("box", tuple(float(a) for a in aabb[3:]), tuple(centre), tuple(quat)))
    return out


@dataclass(eq=False)
class _Cell:
    """A compiled workcell for one liquid configuration, reused across runs (see :func:`_cell`)."""

    scene: Scene
    dyn: ArmDynamics
    key_id: int
    cup_id: int
    cup_qadr: int
    cup_vadr: int
    liq_ids: np.ndarray
    liq_offset: np.ndarray  # (n, 3) liquid body positions relative to the cup's base centre [m]
    place_site: int
    rec_bodies: list[int]
    shapes: list[list[tuple[Any, ...]]]
    grip_cup: np.ndarray  # (ngeom,) int8: 1 a geom of the gripper, 2 of the cup body, else 0 (_touches)
    robot_env: np.ndarray  # (ngeom,) int8: 1 a geom of the arm or the gripper, 2 of the world body, else 0
    furniture: list[tuple[str, tuple[float, ...], tuple[float, ...], tuple[int, ...]]]  # PickPlaceTrack.furniture


_CELLS: dict[tuple[LiquidParams | None, float], _Cell] = {}


def clear_cache() -> None:
    """Forget the compiled workcells (the next run builds them again; results do not change)."""
    _CELLS.clear()


def _cell(lp: LiquidParams | None, timestep: float) -> _Cell:
    """The workcell with liquid ``lp`` (None: an empty cup) stepping ``timestep`` [s], compiled once per
    configuration.

    It is always built with the cup at :data:`DEFAULT_CUP_POS` (the liquid
    settled there) and the place mark at :data:`DEFAULT_PLACE_POS`; a run moves
    the cup, the liquid and the mark to its own positions (:func:`_place`), so
    a run's numbers never depend on the runs before it.
    """
    cell = _CELLS.get((lp, timestep))
    if cell is not None:
        return cell
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(DEFAULT_CUP_POS, DEFAULT_PLACE_POS, liquid=lp, timestep=timestep)
    m = scene.model
    # Bodies at rest (the cup and its liquid on the table before the grasp and after the place) sleep:
    # MuJoCo skips them until something touches them. Only this simulation's own model: a body moved
    # kinematically (robot/calibration.py) would not wake up.
    m.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_SLEEP)
    d = mujoco.MjData(m)
    scene.reset(d)
    dyn = ArmDynamics.from_scene(scene, d)
    cup_id = m.body(CUP_BODY).id
    jnt = m.body_jntadr[cup_id]
    liq_ids = liquid_body_ids(m)
    rec_bodies = [b for b in range(1, m.nbody) if m.body(b).name.startswith(("link", GRIPPER_PREFIX))]
    cell = _Cell(
        scene=scene, dyn=dyn, key_id=int(m.key("ready").id), cup_id=int(cup_id),
        cup_qadr=int(m.jnt_qposadr[jnt]), cup_vadr=int(m.jnt_dofadr[jnt]), liq_ids=liq_ids,
        liq_offset=m.body_pos[liq_ids] - np.asarray(DEFAULT_CUP_POS, float),
        place_site=int(m.site("place_target").id), rec_bodies=rec_bodies,
        shapes=[_body_shapes(m, b) for b in rec_bodies],
        grip_cup=_sides(np.array([m.body(int(b)).name.startswith(GRIPPER_PREFIX) for b in m.geom_bodyid]),
                        m.geom_bodyid == cup_id),
        robot_env=_sides(np.isin(m.geom_bodyid, rec_bodies), m.geom_bodyid == 0),
        furniture=_furniture(m),
    )
    _CELLS[(lp, timestep)] = cell
    return cell


def period_steps(period_s: float, timestep: float = TIMESTEP, *, what: str = "recording",
                 key: str = "robot.record_period") -> int:
    """The ``what`` period ``period_s`` [s] in physics steps of ``timestep`` [s].

    Raises :class:`RobotModelError` (naming the config ``key``) unless it is a positive whole number of steps.
    """
    timestep = check_timestep(timestep)
    if isinstance(period_s, bool) or not isinstance(period_s, (int, float, np.floating)):
        raise RobotModelError(f"the {what} period must be a number of seconds ({key}), got {period_s!r}")
    n = round(period_s / timestep)
    if n < 1 or abs(n * timestep - period_s) > 1e-9:
        raise RobotModelError(f"the {what} period {period_s} s must be a positive whole number of physics steps "
                              f"of {timestep} s ({key} and robot.timestep in the config)")
    return int(n)


def record_steps(period_s: float, timestep: float = TIMESTEP) -> int:
    """The track's sampling period ``period_s`` [s] in physics steps of ``timestep`` [s] (``record_every``).

    Raises :class:`RobotModelError` unless it is a positive whole number of steps.
    """
    return period_steps(period_s, timestep)


def timing_from_config(robot_cfg: Mapping[str, Any]) -> dict[str, float | int]:
    """``timestep`` [s], ``control_period`` [s] and ``record_every`` [steps] from the config's ``robot`` section
    (``timestep``, ``control_period``, ``record_period``): keyword arguments of :func:`simulate_pick_place`
    and :func:`demo_runs`."""
    timestep = check_timestep(robot_cfg["timestep"])
    control_period = float(robot_cfg["control_period"])
    period_steps(control_period, timestep, what="control", key="robot.control_period")
    return {"timestep": timestep, "control_period": control_period,
            "record_every": record_steps(float(robot_cfg["record_period"]), timestep)}


def _place(cell: _Cell, cup_pos: np.ndarray, place_pos: np.ndarray) -> mujoco.MjData:
    """Fresh data at the "ready" keyframe with the cup (and its settled liquid) at ``cup_pos``
    and the place mark at ``place_pos``: every position-dependent model field is set here."""
    m = cell.scene.model
    m.body_pos[cell.cup_id] = cup_pos
    if cell.liq_ids.size:
        m.body_pos[cell.liq_ids] = cup_pos + cell.liq_offset  # slide joints: qpos is the offset from here
    m.site_pos[cell.place_site] = place_pos
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, cell.key_id)
    d.qpos[cell.cup_qadr : cell.cup_qadr + 3] = cup_pos
    mujoco.mj_forward(m, d)
    return d


def _furniture(model: mujoco.MjModel) -> list[tuple[str, tuple[float, ...], tuple[float, ...], tuple[int, ...]]]:
    """The world's boxes (the table and the shelf) as ``(name, centre, half-extents, rgba 0-255)`` [m, world]."""
    out = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] == 0 and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            rgba = tuple(int(round(255 * float(c))) for c in model.geom_rgba[g])
            out.append((model.geom(g).name, tuple(float(v) for v in model.geom_pos[g]),
                        tuple(float(v) for v in model.geom_size[g]), rgba))
    return out


def _touches(d: mujoco.MjData, side: np.ndarray) -> bool:
    """Whether any active contact is between a geom of side 1 and one of side 2 (``side``: (ngeom,) int8 of
    0, 1 and 2; see :func:`_sides`)."""
    if d.ncon == 0:
        return False
    s = side[d.contact.geom]
    return bool((s[:, 0] * s[:, 1] == 2).any())


def _sides(side_1: np.ndarray, side_2: np.ndarray) -> np.ndarray:
    """The (ngeom,) int8 codes of :func:`_touches` from two disjoint geom masks: 1, 2, else 0."""
    if np.any(side_1 & side_2):
        raise RobotModelError("a geom cannot be on both sides of a contact test")
    return side_1.astype(np.int8) + 2 * side_2.astype(np.int8)


def _index(adr: np.ndarray) -> slice | np.ndarray:
    """A slice for contiguous addresses (cheaper than fancy indexing in the loop)."""
    adr = np.asarray(adr)
    if adr.size and np.array_equal(adr, np.arange(adr[0], adr[0] + adr.size)):
        return slice(int(adr[0]), int(adr[0]) + adr.size)
    return adr


def simulate_pick_place(
    mode: ModeParams,
    fill_fraction: float,
    cup_pos: np.ndarray | tuple[float, float, float],
    place_pos: np.ndarray | tuple[float, float, float],
    *,
    task_params: TaskParams,
    liquid_params: LiquidParams | None = None,
    record_every: int | None = None,
    with_track: bool = True,
    box_first: bool = True,
    stop_when_settled: bool = True,
    timestep: float = TIMESTEP,
    control_period: float = CONTROL_PERIOD,
) -> PickPlaceResult:
    """Simulate one pick and place of the cup in ``mode`` with the cup filled to ``fill_fraction``.

    ``mode``: the handling mode (``modes_from_config(robot_cfg)[label]``, or
    :data:`~carefulness.robot.modes.CAREFUL` / :data:`~carefulness.robot.modes.NOT_CAREFUL`);
    ``fill_fraction``: liquid level as a fraction of the cup's inner height,
    in [0, 1] (0: no liquid spheres at all; :data:`FILL_LEVELS` maps the
    conditions); ``cup_pos``, ``place_pos`` [m, world]: the cup's base centre
    before and the place point (:data:`~carefulness.robot.scene.DEFAULT_CUP_POS`,
    :data:`~carefulness.robot.scene.DEFAULT_PLACE_POS`); ``task_params``:
    timing and geometry of the task (``TaskParams.from_config(robot_cfg)``);
    ``liquid_params``: the sphere proxy (default :class:`LiquidParams`; its
    ``fill_fraction`` is replaced by ``fill_fraction``); ``record_every``:
    track sampling period in physics steps (``timestep`` each; None: :data:`RECORD_PERIOD`, :func:`record_steps`);
    ``with_track``: keep
    the sampled track; ``box_first``: the controller's shortcut
    (:class:`~carefulness.robot.qp.controller.QPController`; False hands every
    step to ProxSuite, for comparisons); ``stop_when_settled``: end the run at
    the task's end when the released cup has been at rest for :data:`REST_HOLD_S`
    by then, else as soon as it has, at most :data:`SETTLE_AFTER_S` after the
    task (False: always simulate the whole :data:`SETTLE_AFTER_S`; the outcome
    is the same, the track longer); ``timestep`` [s]: the physics step
    (:data:`~carefulness.robot.model.TIMESTEP`); ``control_period`` [s]: one QP every this long, a whole
    number of physics steps (:data:`~carefulness.robot.model.CONTROL_PERIOD`): the torques and the gripper
    command are held between (a zero-order hold, as on the robot's torque interface).

    The compiled workcell is kept per liquid configuration (:func:`clear_cache`
    forgets it): a run moves the cup and its liquid to ``cup_pos`` and starts
    from fresh simulation data, so its numbers do not depend on earlier runs.
    Raises :class:`RobotModelError` on bad arguments.
    """
    if not isinstance(mode, ModeParams):
        raise RobotModelError(f"mode must be a ModeParams (see carefulness.robot.modes), got {mode!r}")
    if not isinstance(task_params, TaskParams):
        raise RobotModelError(f"task_params must be a TaskParams, got {task_params!r}")
    if isinstance(fill_fraction, (bool, str)) or not isinstance(fill_fraction, (int, float, np.floating)):
        raise RobotModelError(
            f"fill_fraction must be a number in [0, 1] (FILL_LEVELS maps the conditions), got {fill_fraction!r}"
        )
    params = mode
    ff = float(fill_fraction)
    if record_every is None:
        record_every = record_steps(RECORD_PERIOD, timestep)
    if isinstance(record_every, bool) or not isinstance(record_every, (int, np.integer)) or record_every < 1:
        raise RobotModelError(f"record_every must be a positive whole number of steps, got {record_every!r}")
    lp = liquid_params or LiquidParams()
    lp = LiquidParams(**{**lp.__dict__, "fill_fraction": ff})
    cup_xyz = np.array(cup_pos, float).reshape(-1)
    place_xyz = np.array(place_pos, float).reshape(-1)
    if cup_xyz.shape != (3,) or place_xyz.shape != (3,) or not np.all(np.isfinite([*cup_xyz, *place_xyz])):
        raise RobotModelError("cup_pos and place_pos must be finite 3-vectors [m]")
    timestep = check_timestep(timestep)
    every = period_steps(control_period, timestep, what="control", key="robot.control_period")
    cell = _cell(lp if lp.count() > 0 else None, timestep)
    scene, dyn = cell.scene, cell.dyn
    m = scene.model
    d = _place(cell, cup_xyz, place_xyz)
    dyn.reset_data()
    qa, va = _index(scene.arm_qpos_adr), _index(scene.arm_dof_adr)
    act, gact = _index(scene.arm_actuators), scene.gripper_actuator
    ctrl = QPController(dyn, params, dt=every * m.opt.timestep, q_posture=d.qpos[qa].copy(), box_first=box_first)
    site = d.site(scene.tool_site)
    start = site.xpos.copy()
    traj = pick_and_place(start, cup_xyz, place_xyz, GRASP_ROT, params, task_params)
    seg_t0 = np.cumsum([0.0] + [s.duration for s in traj.moves])
    names = [s.name for s in traj.moves]
    t_lift = float(seg_t0[names.index("lift")])
    t_release = float(seg_t0[names.index("open")])
    liq_ids = cell.liq_ids
    cup_id = cell.cup_id
    cup_qvel = cell.cup_vadr
    rec_bodies = cell.rec_bodies
    tau_max = dyn.tau_max
    dt = m.opt.timestep
    n = int(round((traj.duration + SETTLE_AFTER_S) / dt))
    k_task_end = int(round(traj.duration / dt))
    hold = max(1, int(round(REST_HOLD_S / dt)))
    # The references of every step, computed at once (the target holds still after the task).
    P, V, A, seg_idx = traj.sample(np.arange(n) * dt)
    grip_cmd = np.array([s.gripper for s in traj.moves])[seg_idx]
    o_req = [s.orientation_required for s in traj.moves]
    rot = traj.rot
    n_ctrl = -(-n // every)  # control steps: at k = 0, every, 2 every, ...
    qp_us = np.zeros(n_ctrl)
    qp_iter = np.zeros(n_ctrl, dtype=np.int64)
    ctrl_us = np.zeros(n_ctrl)
    phys_us = np.zeros(n)
    taus = np.zeros((n_ctrl, 7))
    peak_tilt = peak_grip_tilt = peak_acc = 0.0
    v_prev = d.qvel[cup_qvel : cup_qvel + 3].copy()
    cup_v, cup_w = d.qvel[cup_qvel : cup_qvel + 3], d.qvel[cup_qvel + 3 : cup_qvel + 6]
    grip_cup, robot_env = cell.grip_cup, cell.robot_env
    env_contacts = 0
    k_release = int(np.ceil(t_release / dt - 1e-9))
    rest_v2, rest_w2 = REST_SPEED**2, REST_ANGULAR_SPEED**2
    settled_at: int | None = None  # the step after which the cup has been released and at rest
    samples: dict[str, list] = {k: [] for k in ("t", "bp", "bq", "cp", "cq", "liq", "tau", "tilt", "qp", "seg")}
    qpos, qvel, dctrl = d.qpos, d.qvel, d.ctrl
    perf = time.perf_counter
    step = ctrl.step
    mj_step = mujoco.mj_step
    # One target, its fields assigned at every step (no angular reference: the shared zeros).
    target = TaskTarget(pos=P[0], vel=V[0], acc=A[0], rot=rot)
    wall0 = perf()
    n_run = n
    j = 0  # control steps taken
    for k in range(n):
        if k % every == 0:  # a control step: new torques and gripper command, held until the next one
            target.pos, target.vel, target.acc = P[k], V[k], A[k]
            target.orientation_required = o_req[seg_idx[k]]
            t0 = perf()
            out = step(qpos[qa], qvel[va], target)
            ctrl_us[j] = perf() - t0
            tau = out.tau
            dctrl[act] = tau
            dctrl[gact] = grip_cmd[k]
            qp_us[j] = out.solve_time_us
            qp_iter[j] = out.iterations
            taus[j] = tau
            j += 1
        t1 = perf()
        mj_step(m, d)
        phys_us[k] = perf() - t1
        if k >= k_release:  # released and at rest: the cheap velocity test first, then the contacts
            if cup_v.dot(cup_v) < rest_v2 and cup_w.dot(cup_w) < rest_w2 and not _touches(d, grip_cup):
                if settled_at is None:
                    settled_at = k
            else:
                settled_at = None
            # The outcome is known: the task is over and the released cup has rested long enough (nothing
            # moves it again: the gripper has withdrawn and holds still).
            if stop_when_settled and k >= k_task_end and settled_at is not None and k - settled_at >= hold:
                n_run = k + 1
        if k % record_every == 0:
            t = k * dt
            if _touches(d, robot_env):
                env_contacts += 1
            carried = t_lift <= t <= t_release
            R = d.xmat[cup_id].reshape(3, 3)
            cup_tilt = upright_tilt_deg(R)
            grip_tilt = tilt_deg(site.xmat.reshape(3, 3), TOOL_UP)
            v = d.qvel[cup_qvel : cup_qvel + 3]
            dv = v - v_prev
            acc = math.sqrt(dv.dot(dv)) / (record_every * dt)
            v_prev = v.copy()
            if carried:
                peak_tilt = max(peak_tilt, cup_tilt)
                peak_grip_tilt = max(peak_grip_tilt, grip_tilt)
                peak_acc = max(peak_acc, acc)
            if with_track:
                samples["t"].append(t + dt)
                samples["bp"].append(d.xpos[rec_bodies].copy())
                samples["bq"].append(d.xquat[rec_bodies].copy())
                samples["cp"].append(d.xpos[cup_id] + R[:, 2] * (CUP.height / 2))
                samples["cq"].append(d.xquat[cup_id].copy())
                if liq_ids.size:
                    samples["liq"].append(d.xpos[liq_ids].copy())
                samples["tau"].append(tau.copy())
                samples["tilt"].append(grip_tilt)
                samples["qp"].append(out.solve_time_us)
                samples["seg"].append(names[seg_idx[k]])
        if n_run <= k + 1:
            break
    wall = perf() - wall0
    n = n_run
    phys_us = phys_us[:n] * 1e6
    ctrl_us, qp_us, qp_iter, taus = ctrl_us[:j] * 1e6, qp_us[:j], qp_iter[:j], taus[:j]
    violations = int(np.count_nonzero(np.any(np.abs(taus) > tau_max, axis=1)))
    R = d.xmat[cup_id].reshape(3, 3)
    cup_final = d.xpos[cup_id].copy()
    spilled = spilled_mask(m, d, lp, ids=liq_ids)
    track = None
    if with_track:
        track = PickPlaceTrack(
            t=np.array(samples["t"]),
            body_names=[m.body(b).name for b in rec_bodies],
            body_pos=np.array(samples["bp"]),
            body_quat=_quat_xyzw(np.array(samples["bq"])),
            shapes=[list(s) for s in cell.shapes],
            cup_pos=np.array(samples["cp"]),
            cup_quat=_quat_xyzw(np.array(samples["cq"])),
            liquid=np.array(samples["liq"]) if liq_ids.size else None,
            joint_torque=np.array(samples["tau"]),
            gripper_tilt_deg=np.array(samples["tilt"]),
            qp_time_us=np.array(samples["qp"]),
            move=samples["seg"],
            liquid_radius=lp.radius,
            furniture=list(cell.furniture),
        )
    return PickPlaceResult(
        mode=params.name,
        fill_fraction=ff,
        completion_time_s=(settled_at + 1) * dt if settled_at is not None else n * dt,
        planned_duration_s=traj.duration,
        cup_settled=settled_at is not None,
        release_time_s=t_release,
        cup_error_m=float(np.linalg.norm(cup_final - place_xyz)),
        cup_final_tilt_deg=upright_tilt_deg(R),
        peak_cup_tilt_deg=peak_tilt,
        peak_gripper_tilt_deg=peak_grip_tilt,
        peak_cup_acc_m_s2=peak_acc,
        spilled_fraction=float(spilled.mean()) if spilled.size else 0.0,
        n_spilled=int(spilled.sum()),
        n_spheres=int(liq_ids.size),
        qp_median_us=float(np.median(qp_us)),
        qp_p99_us=float(np.percentile(qp_us, 99)),
        control_median_us=float(np.median(ctrl_us)),
        control_p99_us=float(np.percentile(ctrl_us, 99)),
        physics_median_us=float(np.median(phys_us)),
        physics_p99_us=float(np.percentile(phys_us, 99)),
        qp_iterations_mean=float(qp_iter.mean()) if j else 0.0,
        qp_iterations_max=int(qp_iter.max()) if j else 0,
        n_fallbacks=ctrl.n_fallbacks,
        torque_violations=violations,
        n_steps=n,
        wall_time_s=wall,
        cup_final_pos=cup_final,
        track=track,
        controller_time_s=float(ctrl_us.sum() * 1e-6),
        physics_time_s=float(phys_us.sum() * 1e-6),
        qp_proxsuite_steps=ctrl.n_proxsuite,
        env_contact_steps=env_contacts,
        n_control_steps=j,
    )


def demo_runs(
    modes: Mapping[str, ModeParams], task_params: TaskParams, *, record_every: int | None = None,
    timestep: float = TIMESTEP, control_period: float = CONTROL_PERIOD,
) -> dict[str, PickPlaceResult]:
    """The robot demo: one careful and one not-careful pick and place of a full cup, with tracks.

    ``modes`` holds ``careful`` and ``not_careful`` (``modes_from_config(robot_cfg)``);
    the cup starts at :data:`~carefulness.robot.scene.DEFAULT_CUP_POS` filled to
    ``FILL_LEVELS["full"]`` and goes to :data:`~carefulness.robot.scene.DEFAULT_PLACE_POS`;
    ``record_every``, ``timestep`` and ``control_period``: as in :func:`simulate_pick_place`. Returns the two
    results by mode name (careful first).
    """
    missing = [m for m in MODE_NAMES if m not in modes]
    if missing:
        raise RobotModelError(f"demo_runs needs the modes {list(MODE_NAMES)}; missing {missing}")
    return {
        name: simulate_pick_place(modes[name], FILL_LEVELS["full"], DEFAULT_CUP_POS, DEFAULT_PLACE_POS,
                                  task_params=task_params, record_every=record_every, timestep=timestep,
                                  control_period=control_period)
        for name in MODE_NAMES
    }
