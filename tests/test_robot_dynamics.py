"""One model, two engines: Pinocchio (parsed from the MJCF) agrees with MuJoCo."""

import mujoco
import numpy as np
import pytest

from carefulness.robot.dynamics import ArmDynamics, mujoco_arm_terms
from carefulness.robot.scene import build_scene


@pytest.fixture(scope="module", params=[False, True], ids=["arm_only", "with_gripper"])
def setup(request):
    scene = build_scene(with_gripper=request.param, with_cup=False)
    return scene, ArmDynamics.from_scene(scene)


def _random_states(dyn, n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield rng.uniform(dyn.q_min, dyn.q_max), rng.uniform(-2.0, 2.0, 7)


def test_mass_matrix_bias_and_jacobian_match_mujoco(setup):
    scene, dyn = setup
    d = mujoco.MjData(scene.model)
    scene.reset(d)
    for q, qd in _random_states(dyn, 20):
        d.qpos[scene.arm_qpos_adr] = q
        d.qvel[:] = 0.0
        d.qvel[scene.arm_dof_adr] = qd
        M, bias, J = mujoco_arm_terms(scene, d, scene.tool_site)
        t = dyn.terms(q, qd)
        assert np.abs(M - t.M).max() < 1e-8
        assert np.abs(bias - t.h).max() < 1e-8
        assert np.abs(J - t.J).max() < 1e-8
        np.testing.assert_allclose(t.pos, d.site(scene.tool_site).xpos, atol=1e-10)
        np.testing.assert_allclose(t.rot, d.site(scene.tool_site).xmat.reshape(3, 3), atol=1e-10)
        # flange Jacobian too
        _, _, Jf = mujoco_arm_terms(scene, d, "flange")
        assert np.abs(Jf - dyn.terms(q, qd, frame=dyn.flange_frame).J).max() < 1e-8


def test_jdot_qd_matches_finite_difference(setup):
    _, dyn = setup
    for q, qd in _random_states(dyn, 5, seed=1):
        eps = 1e-6
        J0 = dyn.terms(q - eps * qd, qd).J
        J1 = dyn.terms(q + eps * qd, qd).J
        fd = (J1 - J0) / (2 * eps) @ qd
        np.testing.assert_allclose(dyn.terms(q, qd).Jdqd, fd, atol=1e-5)


def test_damping_and_limits_come_from_the_mjcf(setup):
    scene, dyn = setup
    m = scene.model
    np.testing.assert_allclose(dyn.damping, m.dof_damping[scene.arm_dof_adr])
    np.testing.assert_allclose(dyn.tau_max, m.actuator_ctrlrange[scene.arm_actuators, 1])
    np.testing.assert_allclose(dyn.q_max, m.jnt_range[[m.joint(f"joint{i}").id for i in range(1, 8)], 1])
