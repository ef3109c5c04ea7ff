"""The KUKA LBR iiwa 14 R820 as an MJCF, generated in code from ``iiwa14.yaml``.

The yaml file shipped beside this module holds the robot's facts (link frames,
masses, inertias, joint, torque and speed limits, collision spheres). This
module turns those facts into a :class:`mujoco.MjSpec`; that spec (and the MJCF
text it exports) is the project's only robot model: the Pinocchio model in
:mod:`carefulness.robot.dynamics` is parsed from the same MJCF.

Units: SI (m, kg, kg m^2, rad, N m, rad/s). Frames: every body frame is given
relative to its parent; each joint turns about its body's local z axis.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import mujoco
import numpy as np
import yaml

from carefulness.errors import RobotModelError

__all__ = [
    "ARM_JOINTS",
    "FLANGE_SITE",
    "SPEED_LIMIT_NUMERIC",
    "CONTROL_PERIOD",
    "TIMESTEP",
    "ArmBody",
    "ArmFacts",
    "arm_mjcf",
    "build_arm_spec",
    "check_timestep",
    "default_facts_path",
    "load_facts",
]

#: Names of the seven arm joints, base to flange.
ARM_JOINTS: tuple[str, ...] = tuple(f"joint{i}" for i in range(1, 8))
#: Name of the site at the tool flange (link7 frame + ``flange_offset``).
FLANGE_SITE = "flange"
#: Name of the numeric custom field holding the joint speed limits [rad/s].
SPEED_LIMIT_NUMERIC = "max_joint_speed_rad_s"
#: Physics step [s] (the robot stage's outcome table with 1 ms steps and a QP every step agrees with this
#: one and :data:`CONTROL_PERIOD` within carefulness.bench.outcomes' tolerances; with 4 ms steps it does
#: not). MuJoCo keeps every contact's time constant at least twice the step, so the finger pads' and the
#: liquid's 4 ms act as 5 ms here (the liquid's spill tilts are the same: robot/calibration.py).
TIMESTEP = 0.0025
#: Control period [s]: the QP controller computes the torques every this long and they are held between
#: (200 Hz; the period of KUKA's FRI torque overlay ranges 1 to 5 ms). A whole number of physics steps.
CONTROL_PERIOD = 0.005

DEFAULT_ARMATURE = 0.1  # kg m^2, reflected rotor inertia (same value on every joint)
DEFAULT_DAMPING = 0.5  # N m s / rad, viscous joint damping


@dataclass(frozen=True)
class ArmBody:
    """One body of the arm, in its parent's frame (SI units)."""

    name: str
    parent: str
    pos: tuple[float, float, float]
    quat_wxyz: tuple[float, float, float, float]
    mass: float
    com: tuple[float, float, float]
    diag_inertia: tuple[float, float, float]
    joint: str | None
    joint_limit_rad: float | None
    collision_spheres: tuple[tuple[tuple[float, float, float], float], ...]
    flange_offset: tuple[float, float, float] | None = None


@dataclass(frozen=True)
class ArmFacts:
    """The robot facts of ``iiwa14.yaml`` (SI units, radians)."""

    robot: str
    bodies: tuple[ArmBody, ...]
    home_q: np.ndarray  # (7,) rad
    max_torque: np.ndarray  # (7,) N m
    max_speed: np.ndarray  # (7,) rad/s

    @property
    def joint_limits(self) -> np.ndarray:
        """(7,) symmetric joint position limits [rad]."""
        return np.array([b.joint_limit_rad for b in self.bodies if b.joint is not None])


def _vec(x: object, n: int, what: str) -> tuple[float, ...]:
    try:
        v = tuple(float(a) for a in x)  # type: ignore[union-attr]
    except TypeError as exc:
        raise RobotModelError(f"{what}: expected a list of {n} numbers, got {x!r}") from exc
    if len(v) != n or not all(math.isfinite(a) for a in v):
        raise RobotModelError(f"{what}: expected {n} finite numbers, got {x!r}")
    return v


def default_facts_path() -> Path:
    """Path of the robot facts shipped inside the package."""
    return Path(str(resources.files("carefulness.robot") / "iiwa14.yaml"))


def load_facts(path: str | Path | None = None) -> ArmFacts:
    """Read and validate the robot facts (default: the copy shipped with the package).

    A file is parsed once per process while it stays unchanged (same size and
    modification time): the arrays of the facts returned are read-only, and
    shared by every caller. Raises :class:`RobotModelError` naming the offending field.
    """
    p = Path(path) if path is not None else default_facts_path()
    try:
        st = p.stat()
    except FileNotFoundError as exc:
        raise RobotModelError(f"robot facts not found at {p}; pass the path of iiwa14.yaml") from exc
    return _parse_facts(p, st.st_mtime_ns, st.st_size)


#: libyaml's loader where PyYAML was built with it (the same documents, ten times faster).
_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@functools.lru_cache(maxsize=8)
def _parse_facts(p: Path, mtime_ns: int, size: int) -> ArmFacts:
    """:func:`load_facts` of one version of a file (the cache key is its path, modification time and size)."""
    try:
        raw = yaml.load(p.read_text(), Loader=_YAML_LOADER)
    except yaml.YAMLError as exc:
        raise RobotModelError(f"{p}: not valid YAML: {exc}") from exc
    if not isinstance(raw, dict) or "bodies" not in raw:
        raise RobotModelError(f"{p}: expected a mapping with a 'bodies' list")
    bodies = []
    for i, b in enumerate(raw["bodies"]):
        where = f"{p}: bodies[{i}] ({b.get('name', '?')})"
        try:
            mass = float(b["mass"])
            if mass <= 0:
                raise RobotModelError(f"{where}: mass must be positive, got {mass}")
            inertia = _vec(b["diag_inertia"], 3, f"{where}.diag_inertia")
            if min(inertia) <= 0:
                raise RobotModelError(f"{where}: diag_inertia must be positive")
            spheres = tuple(
                (_vec(s["pos"], 3, f"{where}.collision_spheres.pos"), float(s["radius"]))
                for s in b.get("collision_spheres", [])
            )
            bodies.append(
                ArmBody(
                    name=str(b["name"]),
                    parent=str(b["parent"]),
                    pos=_vec(b["pos"], 3, f"{where}.pos"),  # type: ignore[arg-type]
                    quat_wxyz=_vec(b["quat_wxyz"], 4, f"{where}.quat_wxyz"),  # type: ignore[arg-type]
                    mass=mass,
                    com=_vec(b["com"], 3, f"{where}.com"),  # type: ignore[arg-type]
                    diag_inertia=inertia,  # type: ignore[arg-type]
                    joint=b.get("joint"),
                    joint_limit_rad=float(b["joint_limit_rad"]) if "joint" in b else None,
                    collision_spheres=spheres,  # type: ignore[arg-type]
                    flange_offset=(
                        _vec(b["flange_offset"], 3, f"{where}.flange_offset")  # type: ignore[arg-type]
                        if "flange_offset" in b
                        else None
                    ),
                )
            )
        except KeyError as exc:
            raise RobotModelError(f"{where}: missing field {exc.args[0]!r}") from exc
    joints = tuple(b.joint for b in bodies if b.joint is not None)
    if joints != ARM_JOINTS:
        raise RobotModelError(f"{p}: expected joints {ARM_JOINTS}, got {joints}")
    if bodies[-1].flange_offset is None:
        raise RobotModelError(f"{p}: the last body must give flange_offset (the gripper mount)")
    torque = np.array(_vec(raw["max_joint_torque_nm"], 7, "max_joint_torque_nm"))
    speed = np.deg2rad(_vec(raw["max_joint_speed_deg_s"], 7, "max_joint_speed_deg_s"))
    home = np.array(_vec(raw["home_configuration_rad"], 7, "home_configuration_rad"))
    for a in (torque, speed, home):
        a.flags.writeable = False  # shared by every caller of load_facts
    return ArmFacts(str(raw.get("robot", "iiwa14")), tuple(bodies), home, torque, speed)


def check_timestep(timestep: object) -> float:
    """``timestep`` [s] as a float; raises :class:`RobotModelError` unless it is a number in (0, 0.01]."""
    if isinstance(timestep, bool) or not isinstance(timestep, (int, float, np.floating)) or not 0 < timestep <= 0.01:
        raise RobotModelError(f"timestep must be a number of seconds in (0, 0.01], got {timestep!r}")
    return float(timestep)


def build_arm_spec(
    facts: ArmFacts | None = None,
    *,
    armature: float = DEFAULT_ARMATURE,
    damping: float = DEFAULT_DAMPING,
    timestep: float = TIMESTEP,
) -> mujoco.MjSpec:
    """The arm alone, as an MjSpec, fixed to the world at the origin.

    Inertials are explicit (``diaginertia`` at the com, frame orientation
    identity); collision geometry is the yaml's sphere cover (group 3);
    visual geometry is one capsule per link (group 2, massless, no contact).
    Actuators are ``motor`` actuators (gear 1) with the data-sheet torque
    limits as ``ctrlrange`` and as the joint ``actuatorfrcrange``. The joint
    speed limits are stored as the custom numeric ``max_joint_speed_rad_s``.
    A site ``flange`` marks the tool flange on link7. ``timestep`` [s]: the
    physics step (:data:`TIMESTEP`).
    """
    facts = facts or load_facts()
    if armature < 0 or damping < 0:
        raise RobotModelError("armature and damping must be non-negative")
    timestep = check_timestep(timestep)
    spec = mujoco.MjSpec()
    spec.modelname = facts.robot
    spec.compiler.degree = False
    spec.compiler.autolimits = True
    spec.option.timestep = timestep
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.add_material(name="iiwa_orange", rgba=[1.0, 0.42, 0.04, 1.0])
    spec.add_material(name="iiwa_grey", rgba=[0.45, 0.45, 0.48, 1.0])

    by_name: dict[str, mujoco.MjsBody] = {"world": spec.worldbody}
    children: dict[str, list[ArmBody]] = {}
    for b in facts.bodies:
        children.setdefault(b.parent, []).append(b)
    for b in facts.bodies:
        if b.parent not in by_name:
            raise RobotModelError(f"body {b.name}: parent {b.parent!r} must be listed before it")
        body = by_name[b.parent].add_body(name=b.name, pos=list(b.pos), quat=list(b.quat_wxyz))
        body.explicitinertial = True
        body.mass = b.mass
        body.ipos = list(b.com)
        body.iquat = [1.0, 0.0, 0.0, 0.0]
        body.inertia = list(b.diag_inertia)
        by_name[b.name] = body
        if b.joint is not None:
            assert b.joint_limit_rad is not None
            body.add_joint(
                name=b.joint,
                type=mujoco.mjtJoint.mjJNT_HINGE,
                axis=[0.0, 0.0, 1.0],
                range=[-b.joint_limit_rad, b.joint_limit_rad],
                limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                armature=armature,
                damping=damping,
            )
        for k, (pos, radius) in enumerate(b.collision_spheres):
            body.add_geom(
                name=f"{b.name}_collision{k}",
                type=mujoco.mjtGeom.mjGEOM_SPHERE,
                size=[radius, 0.0, 0.0],
                pos=list(pos),
                group=3,
                mass=0.0,
                contype=1,
                conaffinity=1,
                rgba=[0.2, 0.6, 0.9, 0.3],
            )
        # Visual: one capsule from the body origin towards each child origin.
        ends = [c.pos for c in children.get(b.name, [])]
        if b.flange_offset is not None:
            ends.append(b.flange_offset)
        for k, end in enumerate(ends):
            radius = 0.06 if b.name != "link7" else 0.045
            if np.linalg.norm(end) < 1e-6:
                continue
            body.add_geom(
                name=f"{b.name}_visual{k}",
                type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                fromto=[0.0, 0.0, 0.0, *end],
                size=[radius, 0.0, 0.0],
                group=2,
                mass=0.0,
                contype=0,
                conaffinity=0,
                material="iiwa_orange" if b.joint and int(b.joint[-1]) % 2 == 0 else "iiwa_grey",
            )
        if b.flange_offset is not None:
            body.add_site(name=FLANGE_SITE, pos=list(b.flange_offset), size=[0.01, 0, 0], group=4)
    # Contacts among the arm's own links are not modelled (the controller
    # keeps to joint limits); only the arm against the scene.
    names = [b.name for b in facts.bodies]
    for i, a in enumerate(names):
        for c in names[i + 1 :]:
            spec.add_exclude(bodyname1=a, bodyname2=c)
    for j, b in zip(ARM_JOINTS, [b for b in facts.bodies if b.joint], strict=True):
        tmax = float(facts.max_torque[ARM_JOINTS.index(j)])
        spec.joint(j).actfrclimited = mujoco.mjtLimited.mjLIMITED_TRUE
        spec.joint(j).actfrcrange = [-tmax, tmax]
        spec.add_actuator(
            name=f"{j}_motor",
            target=j,
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1.0, 0, 0, 0, 0, 0],
            ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            ctrlrange=[-tmax, tmax],
            forcelimited=mujoco.mjtLimited.mjLIMITED_TRUE,
            forcerange=[-tmax, tmax],
        )
    spec.add_numeric(name=SPEED_LIMIT_NUMERIC, data=list(facts.max_speed), size=7)
    spec.add_key(name="home", qpos=list(facts.home_q))
    return spec


def arm_mjcf(facts: ArmFacts | None = None, **kwargs: float) -> str:
    """MJCF text of the arm alone (see :func:`build_arm_spec`)."""
    spec = build_arm_spec(facts, **kwargs)
    spec.compile()
    return spec.to_xml()
