"""robot/liquid.py: the sphere proxy of the water in the cup."""

import mujoco
import numpy as np
import pytest

from carefulness.robot.liquid import LiquidParams, fill_spheres, liquid_body_ids, spilled_fraction, spilled_mask
from carefulness.robot.scene import build_scene


def test_fill_levels_and_liquid_at_rest_inside_the_cup():
    assert fill_spheres(0.0) == 0
    lp = LiquidParams()
    assert lp.count() > 0
    scene = build_scene(liquid=lp)
    m = scene.model
    d = mujoco.MjData(m)
    scene.reset(d)
    assert liquid_body_ids(m).size == lp.count()
    assert spilled_fraction(m, d, lp) == 0.0  # settled in the keyframe
    for _ in range(300):
        d.qfrc_applied[scene.arm_dof_adr] = d.qfrc_bias[scene.arm_dof_adr]
        mujoco.mj_step(m, d)
    assert spilled_fraction(m, d, lp) == 0.0
    # A sphere beside the cup, or fallen past the outside of its wall, has spilled.
    ids = liquid_body_ids(m)
    cup = m.body("cup").id
    q = d.qpos.copy()
    for k, off in ((0, (0.06, 0.0, 0.0)), (1, (0.037, 0.0, -0.05))):
        adr = [m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] == ids[k]]
        d.qpos[adr] = np.asarray(off) + d.xpos[cup] - m.body_pos[ids[k]]
    mujoco.mj_forward(m, d)
    assert spilled_mask(m, d, lp).tolist() == [True, True] + [False] * (lp.count() - 2)
    d.qpos[:] = q
    with pytest.raises(ValueError):
        LiquidParams(fill_fraction=1.5)


def test_each_sphere_stands_for_a_share_of_the_water():
    # Each sphere stands for 1/n of the water: its cone's slope is the tilt at which water has lost
    # that share (the first one: water's own spill angle).
    slopes = np.degrees(LiquidParams().slopes())
    assert abs(slopes[0] - np.degrees(np.arctan(9.4 / 35.0))) < 0.1 and np.all(np.diff(slopes) > 0)
    assert np.degrees(LiquidParams(fill_fraction=0.5).slopes()[0]) > 50.0


def test_a_sphere_touches_only_its_own_cone_and_where_it_lands():
    """The contacts of the liquid are explicit pairs: sphere i with its own cone's geoms and with the floor,
    the table and the shelf, nothing else (no other sphere, no other cone, the cup's walls or the robot)."""
    lp = LiquidParams()
    scene = build_scene(liquid=lp)
    m = scene.model
    ids = liquid_body_ids(m)
    sphere_geoms = {int(m.body_geomadr[b]) for b in ids}
    cone_geoms = {g for g in range(m.ngeom) if m.geom(g).name.startswith("cup_cone")}
    for g in sphere_geoms | cone_geoms:  # out of the dynamic collision detection altogether
        assert m.geom_contype[g] == 0 and m.geom_conaffinity[g] == 0
    landing = {m.geom(name).id for name in ("floor", "table", "shelf")}
    pairs: dict[int, set[int]] = {g: set() for g in sphere_geoms}
    for g1, g2 in zip(m.pair_geom1.tolist(), m.pair_geom2.tolist()):
        sphere, other = (g1, g2) if g1 in sphere_geoms else (g2, g1)  # (the compiler may swap the two)
        assert sphere in sphere_geoms and other not in sphere_geoms
        pairs[sphere].add(other)
    for i, b in enumerate(ids):
        own = {g for g in cone_geoms if m.geom(g).name.startswith(f"cup_cone{i}_")}
        assert len(own) == lp.n_facets + 1
        assert pairs[int(m.body_geomadr[b])] == own | landing
        # each cone is a jointless body in the cup: it moves with the cup's rigid body
        cone_body = m.geom_bodyid[min(own)]
        assert m.body_parentid[cone_body] == m.body("cup").id and m.body_jntnum[cone_body] == 0
    sphere = m.geom(int(m.body_geomadr[ids[0]]))
    np.testing.assert_allclose(m.pair_solref[0], sphere.solref)  # the sphere's contact settings
    np.testing.assert_allclose(m.pair_solimp[0], sphere.solimp)
    assert m.pair_dim[0] == 1  # frictionless, as the spheres' own condim
