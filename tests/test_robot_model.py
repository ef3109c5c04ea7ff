"""robot/model.py: the robot facts and the MJCF of the iiwa 14 generated from them."""

from pathlib import Path

import mujoco
import numpy as np
import pytest

from carefulness.errors import RobotModelError
from carefulness.robot.model import (
    ARM_JOINTS, TIMESTEP, arm_mjcf, build_arm_spec, check_timestep, default_facts_path, load_facts,
)

#: The project's shared robot facts, beside the repository (``../shared``); a user's clone has no such folder.
SHARED = Path(__file__).resolve().parents[2] / "shared" / "robots" / "iiwa14.yaml"


@pytest.mark.skipif(
    not SHARED.is_file(),
    reason=f"{SHARED} is absent: a user's clone has no ../shared, so the packaged copy of iiwa14.yaml cannot be "
    "compared with its source there",
)
def test_packaged_facts_equal_shared_copy():
    # The package ships a verbatim copy of the shared facts file (the only robot facts it reads).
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
    assert m.opt.timestep == TIMESTEP == 0.0025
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


def test_facts_are_parsed_once_per_version_of_the_file(tmp_path):
    f = tmp_path / "facts.yaml"
    text = default_facts_path().read_text()
    f.write_text(text)
    first = load_facts(f)
    assert load_facts(f) is first  # unchanged: the same, shared facts ...
    with pytest.raises(ValueError):
        first.max_torque[0] = 0.0  # ... whose arrays no caller can change
    f.write_text(text.replace("mass: 5.76", "mass: 5.86"))  # edited (another size): read again
    assert load_facts(f) is not first and load_facts(f).bodies != first.bodies
    f.write_text("bodies: [unclosed\n")
    with pytest.raises(RobotModelError, match="not valid YAML"):
        load_facts(f)


def test_the_timestep_is_a_number_of_seconds_in_range():
    assert check_timestep(np.float64(0.002)) == 0.002 and build_arm_spec(timestep=0.001).option.timestep == 0.001
    for bad in (0.0, -0.001, 0.02, True, "0.002", None, float("nan")):
        with pytest.raises(RobotModelError, match="timestep"):
            check_timestep(bad)
    with pytest.raises(RobotModelError, match="timestep"):
        build_arm_spec(timestep=0.05)
