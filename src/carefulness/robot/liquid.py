"""A particle proxy for the water in the cup: small rigid spheres whose escape is counted.

This is **not** a fluid simulation. The liquid is ``n_spheres`` (20) rigid
spheres of 5 mm radius (bodies on three slide joints each); a sphere that
leaves the cup counts as spilled, and :func:`spilled_fraction` is the share
of spheres that did. Each sphere stands for an equal share of the water and
is calibrated against water's *quasi-static* spill:

- Water filled to depth ``h`` in a cylinder of inner radius ``R`` with
  freeboard ``f`` (rim minus level), held at tilt ``theta``, keeps its surface
  horizontal and has lost the share ``(R tan(theta) - f) / h`` of its volume
  (while the surface does not uncover the base). Sphere ``k`` (k = 0 .. n-1)
  stands for the k-th share: it leaves at the tilt ``theta_k`` where that
  share reaches ``k / n``, ``tan(theta_k) = (f + k h / n) / R``. At 90 % fill
  (f = 9.4 mm, h = 84.6 mm) these are 15, 21, 27, 32, 37, ... 69 degrees; at
  50 % fill 53 .. 69 degrees.
- Sphere ``k`` rests in its own invisible **cone** on the cup body (a small
  flat centre and ``n_facets`` planar facets) that rises at the slope
  ``theta_k`` to the rim. A frictionless particle in a cone stays at its
  centre while the effective gravity in the cup frame (gravity minus the
  cup's acceleration) is less than ``theta_k`` from the cup's axis, and
  slides up and over the rim when the excess lasts long enough. So the
  spilled fraction follows both the tilt and the accelerations of the
  motion, a brief excess moves a sphere only part way, and an upright,
  gently moved cup never spills.
- The spheres touch only their own cone and, once spilled, the table, the
  shelf and the floor: never each other (no jamming, few contacts), the
  cup's walls or the robot. These are MuJoCo's explicit contact pairs
  (``<pair>``, with the spheres' contact settings), and neither the spheres
  nor the cones take part in the dynamic collision detection, whose
  broad phase then never sees them.
  The water's mass (less the spheres') is a non-colliding cylinder at its
  true centre of mass.

Measured with :func:`carefulness.robot.calibration.static_spill_tilt` (1 degree steps, 0.25 s held): the
full cup loses its first sphere at 16 degrees (water: 15), the half-full cup
at 56 (water: 53). What the proxy does not have: sloshing (no waves, no
run-up at the wall), so a fast motion spills no more than its effective tilt
and its duration imply; it measures how far and how long a motion exceeded
water's spill angle, not litres lost.

The fill level per condition: ``fill_fraction`` of the cup's inner height
(``empty`` -> no spheres, ``full`` -> 0.9). Each cone is a body of its own,
fixed in the cup (no joint: the cup's rigid body, the same dynamics).

SI units; the cup frame is the cup body's frame (z up from the underside of
its base).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from carefulness.errors import RobotModelError
from carefulness.robot.cup import CUP, CUP_BODY, CupGeometry

__all__ = [
    "LIQUID_PREFIX",
    "LiquidParams",
    "add_liquid",
    "fill_spheres",
    "liquid_body_ids",
    "settle_liquid",
    "spilled_fraction",
    "spilled_mask",
    "sphere_layout",
]

LIQUID_PREFIX = "liquid"
WATER_DENSITY = 1000.0  # kg/m^3
#: Each sphere adds 3 degrees of freedom and ``n_facets + 4`` contact pairs to every step.
MAX_SPHERES = 64
#: What a spilled sphere lands on.
_LANDING_GEOMS = ("floor", "table", "shelf")


@dataclass(frozen=True)
class LiquidParams:
    """The sphere proxy for the liquid (SI units).

    ``fill_fraction``: liquid level as a fraction of the cup's inner height
    (0 = empty: no spheres); ``n_spheres``: number of spheres (each stands for
    an equal share of the water); ``radius`` [m]; ``density`` [kg/m^3] of a
    sphere; ``n_facets``: planar facets of each sphere's cone; ``solref``
    (time constant [s], damping ratio) and ``solimp`` of the sphere contacts;
    ``escape_margin`` [m]: how far beyond the cup's inner radius a sphere
    centre must be to count as spilled.
    """

    fill_fraction: float = 0.9
    n_spheres: int = 20
    radius: float = 0.005
    density: float = WATER_DENSITY
    n_facets: int = 12
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    escape_margin: float = 0.004

    def __post_init__(self) -> None:
        if not 0.0 <= self.fill_fraction <= 1.0:
            raise RobotModelError(f"LiquidParams.fill_fraction must be in [0, 1], got {self.fill_fraction}")
        if self.radius <= 0 or self.density <= 0:
            raise RobotModelError("LiquidParams: radius and density must be positive")
        if not 0 <= self.n_spheres <= MAX_SPHERES:
            raise RobotModelError(f"LiquidParams.n_spheres must be in [0, {MAX_SPHERES}]")
        if self.n_facets < 3:
            raise RobotModelError("LiquidParams.n_facets must be at least 3")

    def count(self, cup: CupGeometry = CUP) -> int:
        """Number of spheres for this fill level (:func:`fill_spheres`)."""
        return fill_spheres(self.fill_fraction, self, cup)

    def slopes(self, cup: CupGeometry = CUP) -> np.ndarray:
        """(n,) slope [rad] of each sphere's cone: the static tilt at which water in this cup
        has lost k / n of its volume, k = 0 .. n - 1 (``atan((freeboard + k / n * depth) / R)``)."""
        n = self.count(cup)
        depth = self.fill_fraction * cup.inner_height
        freeboard = cup.inner_height - depth
        k = np.arange(n, dtype=float)
        return np.arctan2(freeboard + k / max(n, 1) * depth, cup.inner_radius)


def fill_spheres(fill_fraction: float, params: LiquidParams | None = None, cup: CupGeometry = CUP) -> int:
    """Spheres for a liquid level at ``fill_fraction`` of the cup's inner height: none for an
    empty cup, else ``n_spheres``."""
    p = params or LiquidParams()
    return 0 if fill_fraction <= 0.0 else int(p.n_spheres)


def _cone(slope: float, p: LiquidParams, cup: CupGeometry) -> tuple[float, float]:
    """(flat radius [m], height of the flat centre [m]) of a cone of ``slope`` ending at the rim."""
    # The smallest flat centre on which the resting sphere touches the flat only (one contact);
    # a wider one lets it slide freely and run up the cone.
    flat = p.radius * math.tan(slope / 2) + 0.001
    return flat, cup.height - (cup.inner_radius - flat) * math.tan(slope)


def sphere_layout(n: int, params: LiquidParams | None = None, cup: CupGeometry = CUP) -> np.ndarray:
    """Initial sphere centres (n, 3) in the cup frame: each on the axis, resting on the flat
    centre of its own cone."""
    p = params or LiquidParams()
    p = LiquidParams(**{**p.__dict__, "n_spheres": n, "fill_fraction": p.fill_fraction or 1e-9})
    out = np.zeros((n, 3))
    for k, a in enumerate(p.slopes(cup)):
        out[k, 2] = _cone(float(a), p, cup)[1] + p.radius
    return out


def add_liquid(
    spec: mujoco.MjSpec,
    cup_pos: np.ndarray,
    params: LiquidParams | None = None,
    *,
    cup_body_name: str = CUP_BODY,
    cup: CupGeometry = CUP,
) -> list[str]:
    """Pour the liquid into the cup of ``spec`` (standing upright at ``cup_pos`` [m], its base's
    underside): one cone per sphere on the cup body, the non-colliding water mass, and
    ``params.count()`` free spheres ``liquid0``, ``liquid1``, ... in the world. Returns the
    sphere body names.

    A sphere touches its own cone and, spilled, the floor, the table and the
    shelf (explicit contact pairs, with the sphere's contact settings), and
    nothing else: no other sphere, no cup wall, nothing of the robot.
    """
    p = params or LiquidParams()
    n = p.count(cup)
    cup_body = spec.body(cup_body_name)
    if cup_body is None:
        raise RobotModelError(f"the spec has no body {cup_body_name!r} to pour the liquid into")
    missing = [name for name in _LANDING_GEOMS if spec.geom(name) is None]
    if missing:
        raise RobotModelError(f"the spec has no geom {missing[0]!r} for spilled liquid to land on")
    if n == 0:
        return []
    R = cup.inner_radius
    t = 0.002  # plate thickness
    nf = p.n_facets
    half_w = R * math.tan(math.pi / nf) + 0.001
    for i, slope in enumerate(p.slopes(cup)):
        flat, z_flat = _cone(float(slope), p, cup)
        rgba = [0.2, 0.45, 0.9, 0.15]
        cone = cup_body.add_body(name=f"cup_cone{i}")  # no joint: fixed in the cup, part of its rigid body
        cone.add_geom(
            name=f"cup_cone{i}_flat", type=mujoco.mjtGeom.mjGEOM_BOX, size=[flat + 0.0005, flat + 0.0005, t / 2],
            pos=[0, 0, z_flat - t / 2], mass=0.0, contype=0, conaffinity=0, rgba=rgba, group=3,
        )
        run = R - flat
        half_l = 0.5 * run / math.cos(slope) + 0.0005
        rho_mid = flat + 0.5 * run
        z_mid = z_flat + 0.5 * run * math.tan(slope)
        qy = np.array([math.cos(-slope / 2), 0, math.sin(-slope / 2), 0])  # radial axis tilted up
        for k in range(nf):
            a = 2 * math.pi * k / nf
            qz = np.array([math.cos(a / 2), 0, 0, math.sin(a / 2)])
            q = np.zeros(4)
            mujoco.mju_mulQuat(q, qz, qy)
            normal = np.array([-math.sin(slope) * math.cos(a), -math.sin(slope) * math.sin(a), math.cos(slope)])
            centre = np.array([rho_mid * math.cos(a), rho_mid * math.sin(a), z_mid]) - normal * t / 2
            cone.add_geom(
                name=f"cup_cone{i}_{k}", type=mujoco.mjtGeom.mjGEOM_BOX, size=[half_l, half_w, t / 2],
                pos=list(centre), quat=list(q), mass=0.0, contype=0, conaffinity=0, rgba=rgba, group=3,
            )
    # The water: a non-colliding cylinder holding its mass (less the spheres') at its true centre
    # of mass.
    h_water = p.fill_fraction * cup.inner_height
    m_spheres = n * p.density * 4.0 / 3.0 * math.pi * p.radius**3
    m_water = max(0.0, WATER_DENSITY * math.pi * R**2 * h_water - m_spheres)
    if m_water > 0:
        cup_body.add_geom(
            name="cup_water", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[R * 0.98, h_water / 2, 0], pos=[0, 0, cup.base_thickness + h_water / 2], mass=m_water,
            contype=0, conaffinity=0, rgba=[0.2, 0.45, 0.9, 0.35], group=1,
        )
    pos = sphere_layout(n, p, cup) + np.asarray(cup_pos, float)
    names = []
    for i in range(n):
        name = f"{LIQUID_PREFIX}{i}"
        body = spec.worldbody.add_body(name=name, pos=list(pos[i]))
        # Frictionless spheres feel no torque: three slide joints (no rotation) are enough.
        for axis, a in zip("xyz", np.eye(3)):
            body.add_joint(name=f"{name}_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(a))
        body.add_geom(
            name=f"{name}_geom",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[p.radius, 0, 0],
            density=p.density,
            condim=1,  # its contact settings: the contact pairs below carry them
            contype=0,
            conaffinity=0,
            solref=list(p.solref),
            solimp=list(p.solimp),
            rgba=[0.2, 0.5, 0.95, 1.0],
        )
        # Contact only through these pairs (contype = conaffinity = 0 on both sides): the sphere's own cone,
        # and where a spilled sphere lands.
        for other in [f"cup_cone{i}_flat", *(f"cup_cone{i}_{k}" for k in range(nf)), *_LANDING_GEOMS]:
            spec.add_pair(geomname1=f"{name}_geom", geomname2=other, condim=1, solref=list(p.solref),
                          solimp=list(p.solimp))
        names.append(name)
    return names


def settle_liquid(model: mujoco.MjModel, qpos: np.ndarray, duration: float = 0.5) -> tuple[np.ndarray, np.ndarray]:
    """Let the spheres settle in the standing cup with everything else held at ``qpos``.

    Returns ``(qpos addresses, settled values)`` of the sphere joints, for the
    scene's keyframes (so a run starts with the liquid at rest in the cup).
    """
    ids = liquid_body_ids(model)
    adr = np.array([model.jnt_qposadr[j] for j in range(model.njnt) if model.jnt_bodyid[j] in set(ids)], int)
    vadr = np.array([model.jnt_dofadr[j] for j in range(model.njnt) if model.jnt_bodyid[j] in set(ids)], int)
    other_q = np.setdiff1d(np.arange(model.nq), adr)
    other_v = np.setdiff1d(np.arange(model.nv), vadr)
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    for _ in range(int(round(duration / model.opt.timestep))):
        mujoco.mj_step(model, d)
        d.qpos[other_q] = qpos[other_q]  # hold the robot and the cup still
        d.qvel[other_v] = 0.0
    return adr, d.qpos[adr].copy()


def liquid_body_ids(model: mujoco.MjModel) -> np.ndarray:
    """Body ids of the liquid spheres (in order), empty when there are none."""
    ids = []
    k = 0
    while True:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, f"{LIQUID_PREFIX}{k}")
        if bid < 0:
            break
        ids.append(bid)
        k += 1
    return np.array(ids, dtype=int)


def _cone_surfaces(model: mujoco.MjModel, n: int, cup: CupGeometry) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(flat radius, flat height, tan(slope)) (n,) of the spheres' cones, read from the model."""
    flat, z, tan = np.zeros(n), np.zeros(n), np.zeros(n)
    for i in range(n):
        g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"cup_cone{i}_flat")
        if g < 0:
            raise RobotModelError(f"the model has no cone for sphere {i}; build it with add_liquid")
        flat[i] = model.geom_size[g][0] - 0.0005
        z[i] = model.geom_pos[g][2] + model.geom_size[g][2]
        tan[i] = (cup.height - z[i]) / (cup.inner_radius - flat[i])
    return flat, z, tan


def spilled_mask(
    model: mujoco.MjModel, data: mujoco.MjData, params: LiquidParams | None = None, cup: CupGeometry = CUP,
    *, ids: np.ndarray | None = None,
) -> np.ndarray:
    """Per sphere: True when it has left the cup.

    In the cup frame, a sphere centre is inside when it lies within the cup's
    inner radius, no more than ``escape_margin`` above the rim, and above its
    own cone (a sphere in the cup always rests on it; one found below it, e.g.
    fallen past the outside of the wall, has spilled). ``data`` must hold
    positions, e.g. after ``mj_step``.
    """
    p = params or LiquidParams()
    ids = liquid_body_ids(model) if ids is None else ids
    if ids.size == 0:
        return np.zeros(0, dtype=bool)
    cid = model.body(CUP_BODY).id
    R = data.xmat[cid].reshape(3, 3)
    local = (data.xpos[ids] - data.xpos[cid]) @ R  # R^T (p - c), row-wise
    rho = np.hypot(local[:, 0], local[:, 1])
    flat, z_flat, tan = _cone_surfaces(model, ids.size, cup)
    surface = z_flat + np.maximum(0.0, rho - flat) * tan
    inside = (rho <= cup.inner_radius) & (local[:, 2] >= surface) & (local[:, 2] <= cup.height + p.escape_margin)
    return ~inside


def spilled_fraction(
    model: mujoco.MjModel, data: mujoco.MjData, params: LiquidParams | None = None, cup: CupGeometry = CUP,
    *, ids: np.ndarray | None = None,
) -> float:
    """Share of the liquid spheres outside the cup (0.0 when the cup holds no spheres)."""
    mask = spilled_mask(model, data, params, cup, ids=ids)
    return float(mask.mean()) if mask.size else 0.0
