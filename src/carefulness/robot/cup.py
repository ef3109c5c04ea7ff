"""The cup the robot handles: its geometry and its MuJoCo body.

The cup is a thin-walled open cylinder (a base disc and a closed ring of box
walls) on a free joint, so that the liquid proxy (:mod:`carefulness.robot.liquid`)
can be poured into it. SI units (m, kg). The cup frame is the cup body's
frame: origin at the centre of the base's underside, z up along the cup's axis.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

__all__ = ["CUP", "CUP_BODY", "CupGeometry", "add_cup"]

#: Name of the cup's body (and, with ``_free``, of its free joint) in the scene.
CUP_BODY = "cup"


@dataclass(frozen=True)
class CupGeometry:
    """An open cylindrical container (m, kg); z up from the bottom of the base disc.

    ``inner_radius`` and ``wall`` (thickness) [m]; ``height`` [m] from the
    base's underside to the rim; ``base_thickness`` [m]; ``n_walls`` box walls
    make the ring; ``mass`` [kg] of the empty cup (a quarter in the base).
    """

    inner_radius: float = 0.035
    wall: float = 0.004
    height: float = 0.10
    base_thickness: float = 0.006
    n_walls: int = 12
    mass: float = 0.15

    @property
    def outer_radius(self) -> float:
        """Outer radius [m]: inner radius plus the wall."""
        return self.inner_radius + self.wall

    @property
    def inner_height(self) -> float:
        """Height of the inside [m]: from the top of the base to the rim."""
        return self.height - self.base_thickness


#: The cup of every simulation.
CUP = CupGeometry()


def add_cup(spec: mujoco.MjSpec, pos: np.ndarray, cup: CupGeometry = CUP) -> mujoco.MjsBody:
    """Add the cup on a free joint to ``spec``; ``pos`` [m, world] is the centre of its base's underside."""
    body = spec.worldbody.add_body(name=CUP_BODY, pos=list(pos))
    body.add_freejoint(name=f"{CUP_BODY}_free")
    n = cup.n_walls
    m_wall = 0.75 * cup.mass / n
    body.add_geom(
        name="cup_base",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[cup.outer_radius, cup.base_thickness / 2, 0],
        pos=[0, 0, cup.base_thickness / 2],
        mass=0.25 * cup.mass,
        rgba=[0.8, 0.1, 0.1, 1],
        friction=[1.0, 0.005, 0.0001],
    )
    r_mid = cup.inner_radius + cup.wall / 2
    # Tangential half-width: the walls overlap slightly so the ring is closed.
    half_w = r_mid * math.tan(math.pi / n) + cup.wall / 2
    wall_h = cup.height - cup.base_thickness
    for k in range(n):
        a = 2 * math.pi * k / n
        # The walls stand on the base disc (only the disc touches the table: 4 contacts, not 100).
        body.add_geom(
            name=f"cup_wall{k}",
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[cup.wall / 2, half_w, wall_h / 2],
            pos=[r_mid * math.cos(a), r_mid * math.sin(a), cup.base_thickness + wall_h / 2],
            quat=[math.cos(a / 2), 0, 0, math.sin(a / 2)],
            mass=m_wall,
            rgba=[0.8, 0.1, 0.1, 1],
            friction=[1.0, 0.005, 0.0001],
        )
    return body
