"""robot/cup.py: the cup's geometry and its MuJoCo body."""

import mujoco
import numpy as np
import pytest

from carefulness.robot.cup import CUP, CUP_BODY, CupGeometry, add_cup


@pytest.mark.parametrize("cup", [CUP, CupGeometry(inner_radius=0.03, n_walls=8, mass=0.2)], ids=["default", "other"])
def test_cup_is_a_closed_ring_of_walls_on_a_base(cup):
    spec = mujoco.MjSpec()
    add_cup(spec, np.array([0.1, 0.2, 0.3]), cup)
    m = spec.compile()
    body = m.body(CUP_BODY)
    assert body.mass[0] == pytest.approx(cup.mass)
    np.testing.assert_allclose(body.pos, [0.1, 0.2, 0.3])
    assert m.jnt_type[body.jntadr[0]] == mujoco.mjtJoint.mjJNT_FREE
    walls = [g for g in range(m.ngeom) if m.geom_bodyid[g] == body.id and m.geom(g).name.startswith("cup_wall")]
    assert len(walls) == cup.n_walls
    inner = min(np.linalg.norm(m.geom_pos[g][:2]) - m.geom_size[g][0] for g in walls)
    assert inner == pytest.approx(cup.inner_radius, abs=1e-6)
    top = max(m.geom_pos[g][2] + m.geom_size[g][2] for g in walls)
    assert top == pytest.approx(cup.height)
    assert cup.outer_radius == pytest.approx(cup.inner_radius + cup.wall)
    assert cup.inner_height == pytest.approx(cup.height - cup.base_thickness)
