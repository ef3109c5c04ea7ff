"""robot/scene.py: the workcell (arm, Menagerie gripper, table, shelf, cup) and its keyframes."""

import mujoco
import numpy as np
import pytest

from carefulness.errors import RobotModelError
from carefulness.robot.cup import CUP
from carefulness.robot.scene import GRASP_ROT, GRIPPER_PREFIX, READY_POS, TOOL_UP, build_scene, tilt_deg


def test_scene_has_menagerie_gripper_and_container_cup():
    scene = build_scene()
    m = scene.model
    gripper_mass = m.body(GRIPPER_PREFIX + "base_mount").subtreemass[0]
    assert 0.85 < gripper_mass < 1.1  # the Menagerie 2F-85 (data sheet: 0.925 kg)
    assert m.actuator(GRIPPER_PREFIX + "fingers_actuator").id == scene.gripper_actuator
    assert m.body("cup").mass[0] == pytest.approx(CUP.mass)
    d = mujoco.MjData(m)
    scene.reset(d)
    assert d.ncon == 0 or all(m.geom_bodyid[c.geom1] != 0 or m.geom(c.geom1).name in ("floor", "table", "shelf")
                              for c in d.contact[: d.ncon])
    # the tool starts clear of everything, cup resting on the table
    tool_bodies = {m.geom_bodyid[c.geom1] for c in d.contact[: d.ncon]} | {m.geom_bodyid[c.geom2] for c in d.contact[: d.ncon]}
    assert all(m.body(b).name in ("world", "cup") for b in tool_bodies)
    # the "ready" keyframe holds the tool at READY_POS in the grasp orientation (upright)
    site = d.site(scene.tool_site)
    np.testing.assert_allclose(site.xpos, READY_POS, atol=1e-5)
    np.testing.assert_allclose(site.xmat.reshape(3, 3), GRASP_ROT, atol=1e-5)
    assert tilt_deg(site.xmat.reshape(3, 3), TOOL_UP) < 1e-3


def test_tilt_deg_measures_the_angle_from_world_z():
    assert tilt_deg(GRASP_ROT, TOOL_UP) == pytest.approx(0.0, abs=1e-6)
    a = np.radians(30.0)
    about_x = np.array([[1.0, 0.0, 0.0], [0.0, np.cos(a), -np.sin(a)], [0.0, np.sin(a), np.cos(a)]])
    assert tilt_deg(about_x @ GRASP_ROT, TOOL_UP) == pytest.approx(30.0)


def test_bad_positions_and_a_liquid_without_cup_are_refused():
    with pytest.raises(RobotModelError, match="finite 3-vectors"):
        build_scene((0.8, np.nan, 0.4), with_gripper=False)
    from carefulness.robot.liquid import LiquidParams

    with pytest.raises(RobotModelError, match="needs the cup"):
        build_scene(with_gripper=False, with_cup=False, liquid=LiquidParams())


def test_upright_tilt_and_clip_unit():
    from carefulness.robot.scene import clip_unit, upright_tilt_deg

    assert upright_tilt_deg(np.eye(3)) == 0.0
    about_y = np.array([[np.cos(0.5), 0, np.sin(0.5)], [0, 1, 0], [-np.sin(0.5), 0, np.cos(0.5)]])
    assert upright_tilt_deg(about_y) == pytest.approx(np.degrees(0.5))
    assert upright_tilt_deg(-np.eye(3)) == pytest.approx(180.0)
    # rounding just beyond +-1 is clipped; NaN stays NaN (a broken state is not reported as upright)
    assert clip_unit(1.0 + 1e-15) == 1.0 and clip_unit(-1.0 - 1e-15) == -1.0 and clip_unit(0.25) == 0.25
    assert np.isnan(clip_unit(float("nan")))


@pytest.mark.parametrize("liquid", [False, True])
def test_the_spec_recompiles_to_the_scene_model_keyframes_included(liquid):
    # build_scene compiles once and fills the keyframes in on the model and on the spec: both must agree,
    # so a user who edits scene.spec and recompiles starts from the same keyframes.
    from carefulness.robot.liquid import LiquidParams, liquid_body_ids

    scene = build_scene(liquid=LiquidParams(fill_fraction=0.9) if liquid else None)
    m, m2 = scene.model, scene.spec.compile()

    def saved(model):
        buf = np.zeros(mujoco.mj_sizeModel(model), np.uint8)
        mujoco.mj_saveModel(model, None, buf)
        return buf

    assert np.array_equal(saved(m), saved(m2))
    home, ready = m.key("home").id, m.key("ready").id
    assert not np.array_equal(m.key_qpos[home], m.key_qpos[ready])  # the ready pose is not the home pose
    assert np.all(m.key_ctrl == 0.0)
    if liquid:
        ids = set(liquid_body_ids(m).tolist())
        adr = [m.jnt_qposadr[j] for j in range(m.njnt) if m.jnt_bodyid[j] in ids]
        # the settled liquid, the same in both keyframes, and not where it was poured
        np.testing.assert_array_equal(m.key_qpos[home, adr], m.key_qpos[ready, adr])
        assert not np.allclose(m.key_qpos[home, adr], m.qpos0[adr])
