"""A granular proxy for the water in the cup: small rigid spheres whose escape is counted.

This is **not** a fluid simulation. The liquid is a few tens of rigid spheres
(bodies on three slide joints each) poured into the cup; a sphere that leaves the cup's inner volume
counts as spilled, and :func:`spilled_fraction` is the share of spheres that
did. Choices, all in :class:`LiquidParams`:

- *Frictionless* (``condim`` 1) spheres, so the pile flows like a liquid
  instead of standing like gravel, with stiff-ish contacts (``solref``
  time constant a few steps) so it settles within a few tenths of a second.
- Only the **surface of the liquid** is modelled: a film of twenty spheres
  of 7 mm radius (a closely packed monolayer, about 19 fit, with one or two
  on top) rests on an invisible, sphere-only disc (the *false bottom*); the
  water below it is a non-colliding mass in the cup (true mass and centre
  of mass). ``film`` (0.04 of the inner height) puts the false bottom so the
  monolayer's centres lie about 7 mm below the rim at 90 % fill (the water
  surface would be 9.4 mm below it): the depth was calibrated so that the
  proxy's static spill tilt matches water's. Measured with
  :func:`static_spill_tilt` (1 degree steps, 0.25 s held each): the default
  full cup loses its first sphere at **13 degrees**; water at 90 % fill
  spills at atan(9.4 / 35) = 15 degrees. The spill comes from the one or
  two spheres on top of the monolayer rolling over the low rim; the packed
  monolayer itself is jammed and barely leaves even at large tilts, so the
  proxy says *whether* the surface spills, not how much water would be
  lost (not-careful transport typically loses one sphere of twenty). The
  tilt depends sharply on the count: 18 spheres (no sphere on top) do not
  spill by 60 degrees, 22 have one above the rim from the start. With the
  earlier deeper film (0.07) the first sphere left at about 52 degrees.
- Contacts: the spheres touch each other, the cup (walls, base, false bottom),
  the table, the shelf and the floor (collision bit 2), never the robot or the
  gripper (bit 1), so they cannot jam the grasp.

The fill level per condition: ``fill_fraction`` of the cup's inner height
(``empty`` -> no spheres, ``full`` -> 0.9); the film sits at that level.

SI units; the cup frame is the cup body's frame (z up from the underside of
its base).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from carefulness.robot.scene import CUP, CUP_BODY, CupGeometry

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
#: Collision bit of the liquid (the robot and the gripper use bit 1 only).
LIQUID_BIT = 2
WATER_DENSITY = 1000.0  # kg/m^3


@dataclass(frozen=True)
class LiquidParams:
    """The sphere proxy for the liquid (SI units).

    ``fill_fraction``: liquid level as a fraction of the cup's inner height
    (0 = empty: no spheres); ``n_spheres``: spheres of the surface film (a
    monolayer with a small heap); ``radius`` [m]; ``density`` [kg/m^3] of a
    sphere; ``film``: depth of the film as a fraction of the inner height (the
    false bottom lies at ``fill_fraction - film``); ``solref`` (time constant
    [s], damping ratio) and ``solimp`` of the sphere contacts; ``gap`` [m]
    between spheres in the initial layout; ``escape_margin`` [m]: how far
    beyond the inner wall or above the rim a sphere centre must be to count as
    spilled.
    """

    fill_fraction: float = 0.9
    n_spheres: int = 20
    radius: float = 0.007
    density: float = WATER_DENSITY
    film: float = 0.04
    solref: tuple[float, float] = (0.004, 1.0)
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    gap: float = 0.0015
    escape_margin: float = 0.004

    def __post_init__(self) -> None:
        if not 0.0 <= self.fill_fraction <= 1.0:
            raise ValueError(f"LiquidParams.fill_fraction must be in [0, 1], got {self.fill_fraction}")
        if not 0.0 < self.film < 1.0:
            raise ValueError(f"LiquidParams.film must be in (0, 1), got {self.film}")
        if self.radius <= 0 or self.density <= 0:
            raise ValueError("LiquidParams: radius and density must be positive")
        if self.n_spheres < 0:
            raise ValueError("LiquidParams.n_spheres must be non-negative")

    @property
    def floor_fraction(self) -> float:
        """Height of the false bottom as a fraction of the cup's inner height (never below 0)."""
        return max(0.0, self.fill_fraction - self.film)

    def count(self, cup: CupGeometry = CUP) -> int:
        """Number of spheres for this fill level (:func:`fill_spheres`)."""
        return fill_spheres(self.fill_fraction, self, cup)


def _inner_height(cup: CupGeometry) -> float:
    return cup.height - cup.base_thickness


def fill_spheres(fill_fraction: float, params: LiquidParams | None = None, cup: CupGeometry = CUP) -> int:
    """Spheres for a liquid level at ``fill_fraction`` of the cup's inner height: none for an
    empty cup, else the surface film's ``n_spheres`` (the film follows the level)."""
    p = params or LiquidParams()
    return 0 if fill_fraction <= 0.0 else int(p.n_spheres)


def sphere_layout(n: int, params: LiquidParams | None = None, cup: CupGeometry = CUP) -> np.ndarray:
    """Initial sphere centres (n, 3) in the cup frame: hexagonal layers from the false bottom up,
    alternate layers shifted, ``gap`` apart (the pile settles from there)."""
    p = params or LiquidParams()
    r, d = p.radius, 2.0 * p.radius + p.gap
    rmax = cup.inner_radius - r - p.gap
    if rmax < 0:
        raise ValueError(f"spheres of radius {r} m do not fit in a cup of inner radius {cup.inner_radius} m")
    layers: list[np.ndarray] = []
    for shift in (0.0, 0.5):
        pts = []
        k = int(math.ceil(rmax / d)) + 2
        for i in range(-k, k + 1):
            for j in range(-k, k + 1):
                x = (i + shift + 0.5 * (j % 2)) * d
                y = j * d * math.sqrt(3.0) / 2.0 + shift * d / (2.0 * math.sqrt(3.0))
                if math.hypot(x, y) <= rmax + 1e-12:
                    pts.append((x, y))
        pts.sort(key=lambda a: (round(math.hypot(*a), 9), math.atan2(a[1], a[0])))
        layers.append(np.array(pts).reshape(-1, 2))
    z0 = cup.base_thickness + p.floor_fraction * _inner_height(cup) + r + p.gap
    dz = d * math.sqrt(2.0 / 3.0) if all(len(a) > 1 for a in layers) else d
    out = []
    layer = 0
    while len(out) < n:
        for x, y in layers[layer % 2]:
            if len(out) == n:
                break
            out.append((x, y, z0 + layer * dz))
        layer += 1
    return np.array(out, dtype=float).reshape(n, 3)


def add_liquid(
    spec: mujoco.MjSpec,
    cup_pos: np.ndarray,
    params: LiquidParams | None = None,
    *,
    cup_body_name: str = CUP_BODY,
    cup: CupGeometry = CUP,
) -> list[str]:
    """Pour the liquid into the cup of ``spec`` (standing upright at ``cup_pos`` [m], its base's
    underside): the false bottom on the cup body and ``params.count()`` free spheres
    ``liquid0``, ``liquid1``, ... in the world. Returns the sphere body names.

    Also gives the cup, the floor, the table and the shelf collision bit 2 so
    the spheres touch them (and nothing of the robot).
    """
    p = params or LiquidParams()
    n = p.count(cup)
    cup_body = spec.body(cup_body_name)
    if cup_body is None:
        raise ValueError(f"the spec has no body {cup_body_name!r} to pour the liquid into")
    both = 1 | LIQUID_BIT
    for g in spec.geoms:
        if g.name in ("floor", "table", "shelf") or g.name.startswith(("cup_base", "cup_wall")):
            g.contype, g.conaffinity = both, both
    if n == 0:
        return []
    h_floor = p.floor_fraction * _inner_height(cup)
    if h_floor > 0:
        # The false bottom (sphere contacts only, massless) and, below it, the water it stands for:
        # a non-colliding cylinder holding that mass at its true centre of mass.
        cup_body.add_geom(
            name="cup_false_bottom",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[cup.inner_radius, 0.001, 0],
            pos=[0, 0, cup.base_thickness + h_floor - 0.001],
            mass=0.0,
            contype=LIQUID_BIT,
            conaffinity=LIQUID_BIT,
            rgba=[0.2, 0.45, 0.9, 0.6],
            group=1,
        )
        cup_body.add_geom(
            name="cup_water_below",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[cup.inner_radius * 0.98, h_floor / 2, 0],
            pos=[0, 0, cup.base_thickness + h_floor / 2],
            mass=WATER_DENSITY * math.pi * cup.inner_radius**2 * h_floor,
            contype=0,
            conaffinity=0,
            rgba=[0.2, 0.45, 0.9, 0.35],
            group=1,
        )
    pos = sphere_layout(n, p, cup) + np.asarray(cup_pos, float)
    names = []
    for k in range(n):
        name = f"{LIQUID_PREFIX}{k}"
        body = spec.worldbody.add_body(name=name, pos=list(pos[k]))
        # Frictionless spheres feel no torque: three slide joints (no rotation) are enough.
        for axis, a in zip("xyz", np.eye(3)):
            body.add_joint(name=f"{name}_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=list(a))
        body.add_geom(
            name=f"{name}_geom",
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            size=[p.radius, 0, 0],
            density=p.density,
            condim=1,
            priority=2,  # the spheres' contact settings win over the cup's and the table's
            contype=LIQUID_BIT,
            conaffinity=LIQUID_BIT,
            solref=list(p.solref),
            solimp=list(p.solimp),
            rgba=[0.2, 0.5, 0.95, 1.0],
        )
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


def spilled_mask(
    model: mujoco.MjModel, data: mujoco.MjData, params: LiquidParams | None = None, cup: CupGeometry = CUP,
    *, ids: np.ndarray | None = None,
) -> np.ndarray:
    """Per sphere: True when it is outside the cup's inner volume.

    In the cup frame, a sphere centre is inside when it lies within the inner
    radius and between the base and the rim, each widened by
    ``escape_margin`` (``data`` must hold positions, e.g. after ``mj_step``).
    """
    p = params or LiquidParams()
    ids = liquid_body_ids(model) if ids is None else ids
    if ids.size == 0:
        return np.zeros(0, dtype=bool)
    cid = model.body(CUP_BODY).id
    R = data.xmat[cid].reshape(3, 3)
    local = (data.xpos[ids] - data.xpos[cid]) @ R  # R^T (p - c), row-wise
    rho = np.hypot(local[:, 0], local[:, 1])
    m = p.escape_margin
    inside = (rho <= cup.inner_radius + m) & (local[:, 2] >= -m) & (local[:, 2] <= cup.height + m)
    return ~inside


def spilled_fraction(
    model: mujoco.MjModel, data: mujoco.MjData, params: LiquidParams | None = None, cup: CupGeometry = CUP,
    *, ids: np.ndarray | None = None,
) -> float:
    """Share of the liquid spheres outside the cup (0.0 when the cup holds no spheres)."""
    mask = spilled_mask(model, data, params, cup, ids=ids)
    return float(mask.mean()) if mask.size else 0.0


def static_spill_tilt(
    params: LiquidParams | None = None,
    *,
    step_deg: float = 1.0,
    hold_s: float = 0.25,
    max_deg: float = 60.0,
    cup: CupGeometry = CUP,
) -> float:
    """Measured tilt [deg] at which the proxy first loses a sphere when the cup is tilted slowly.

    The cup (with the liquid settled in it, no robot) is lifted clear of the
    table and tilted kinematically about a horizontal axis through its base
    centre, ``step_deg`` at a time (each increment over 20 ms), holding
    ``hold_s`` at every angle. Returns the first angle at which a sphere is
    spilled (:func:`spilled_mask`), ``inf`` if none by ``max_deg``.
    """
    import warnings

    from carefulness.robot.scene import build_scene

    p = params or LiquidParams()
    if p.count(cup) == 0:
        return math.inf
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(with_gripper=False, liquid=p, cup=cup)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    cid = m.body(CUP_BODY).id
    jnt = m.body_jntadr[cid]
    qa, va = m.jnt_qposadr[jnt], m.jnt_dofadr[jnt]
    ids = liquid_body_ids(m)
    sphere_v = {m.jnt_dofadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] in set(ids.tolist())}
    other_v = np.array([v for v in range(m.nv) if v not in sphere_v and not va <= v < va + 6], int)
    arm_q = d.qpos.copy()
    lift = np.array([0.0, 0.0, 0.05])
    # Raise the cup and its liquid together (the sphere slide joints carry world offsets).
    for j in range(m.njnt):
        if m.jnt_bodyid[j] in set(ids.tolist()) and m.jnt_type[j] == mujoco.mjtJoint.mjJNT_SLIDE:
            d.qpos[m.jnt_qposadr[j]] += float(m.jnt_axis[j] @ lift)
    d.qpos[qa : qa + 3] += lift
    pivot = d.qpos[qa : qa + 3].copy()
    dt = m.opt.timestep
    ramp = max(1, int(round(0.02 / dt)))
    hold = max(1, int(round(hold_s / dt)))
    quat = np.zeros(4)
    angle = 0.0
    while angle < max_deg + 1e-9:
        for k in range(ramp + hold):
            a = angle + step_deg * min(1.0, (k + 1) / ramp)
            rate = math.radians(step_deg) / (ramp * dt) if k < ramp else 0.0
            mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 1.0, 0.0]), math.radians(a))
            d.qpos[qa : qa + 3] = pivot
            d.qpos[qa + 3 : qa + 7] = quat
            d.qvel[va : va + 6] = 0.0
            d.qvel[va + 3 + 1] = rate  # free joint: angular velocity in the body frame, about local y
            d.qpos[other_v] = arm_q[other_v]  # the arm's dofs come first; hold them still
            d.qvel[other_v] = 0.0
            mujoco.mj_step(m, d)
            if spilled_mask(m, d, p, cup, ids=ids).any():
                return a
        angle += step_deg
    return math.inf
