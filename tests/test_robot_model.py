"""The generated MJCF of the iiwa 14 and the workcell scene."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from carefulness.robot.model import ARM_JOINTS, RobotModelError, arm_mjcf, build_arm_spec, default_facts_path, load_facts
from carefulness.robot.scene import CUP, GRIPPER_PREFIX, build_scene

SHARED = Path(__file__).resolve().parents[2] / "shared" / "robots" / "iiwa14.yaml"


@pytest.mark.skipif(not SHARED.is_file(), reason="shared/ not present")
def test_packaged_facts_equal_shared_copy():
    assert default_facts_path().read_bytes() == SHARED.read_bytes()


def test_arm_mjcf_matches_facts():
    facts = load_facts()
    m = mujoco.MjModel.from_xml_string(arm_mjcf())
    assert m.nq == m.nv == m.nu == 7
    for b in facts.bodies:
        assert m.body(b.name).mass[0] == pytest.approx(b.mass)
        np.testing.assert_allclose(m.body(b.name).ipos, b.com)
        np.testing.assert_allclose(m.body(b.name).inertia, b.diag_inertia)
        np.testing.assert_allclose(m.body(b.name).iquat, [1, 0, 0, 0])
        assert sum(1 for g in range(m.ngeom) if m.geom_bodyid[g] == m.body(b.name).id
                   and m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE) == len(b.collision_spheres)
    for i, j in enumerate(ARM_JOINTS):
        lim = facts.joint_limits[i]
        np.testing.assert_allclose(m.joint(j).range, [-lim, lim])
        a = m.actuator(f"{j}_motor")
        np.testing.assert_allclose(a.ctrlrange, [-facts.max_torque[i], facts.max_torque[i]])
        np.testing.assert_allclose(a.forcerange, [-facts.max_torque[i], facts.max_torque[i]])
    np.testing.assert_allclose(m.numeric("max_joint_speed_rad_s").data, facts.max_speed, rtol=1e-5)
    assert m.opt.timestep == 0.001
    np.testing.assert_allclose(m.site("flange").pos, facts.bodies[-1].flange_offset)


def test_bad_facts_raise_domain_error(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text(default_facts_path().read_text().replace("mass: 5.76", "mass: -1"))
    with pytest.raises(RobotModelError, match="mass must be positive"):
        load_facts(bad)
    with pytest.raises(RobotModelError, match="not found"):
        load_facts(tmp_path / "missing.yaml")
    with pytest.raises(RobotModelError):
        build_arm_spec(damping=-1.0)


def test_scene_has_menagerie_gripper_and_container_cup():
    scene = build_scene()
    m = scene.model
    gripper_mass = m.body(GRIPPER_PREFIX + "base_mount").subtreemass[0]
    assert 0.85 < gripper_mass < 1.1  # the Menagerie 2F-85 (data sheet: 0.925 kg)
    assert m.actuator(GRIPPER_PREFIX + "fingers_actuator").id == scene.gripper_actuator
    cup = m.body("cup")
    assert cup.mass[0] == pytest.approx(CUP.mass)
    walls = [g for g in range(m.ngeom) if m.geom_bodyid[g] == cup.id and m.geom(g).name.startswith("cup_wall")]
    assert len(walls) == CUP.n_walls
    inner = min(np.linalg.norm(m.geom_pos[g][:2]) - m.geom_size[g][0] for g in walls)
    assert inner == pytest.approx(CUP.inner_radius, abs=1e-6)
    d = mujoco.MjData(m)
    scene.reset(d)
    assert d.ncon == 0 or all(m.geom_bodyid[c.geom1] != 0 or m.geom(c.geom1).name in ("floor", "table", "shelf")
                              for c in d.contact[: d.ncon])
    # the tool starts clear of everything, cup resting on the table
    tool_bodies = {m.geom_bodyid[c.geom1] for c in d.contact[: d.ncon]} | {m.geom_bodyid[c.geom2] for c in d.contact[: d.ncon]}
    assert all(m.body(b).name in ("world", "cup") for b in tool_bodies)
