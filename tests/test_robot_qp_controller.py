"""robot/qp/controller.py: the QP controller in real MuJoCo physics (mj_step at 1 kHz with its torques)."""

import numpy as np
import pytest

from _robot_sim import make_sim
from carefulness.robot.qp.controller import QPController, TaskTarget
from carefulness.robot.modes import CAREFUL, NOT_CAREFUL
from carefulness.robot.scene import GRASP_ROT
from carefulness.robot.trajectory import point_to_point

OFFSETS = [np.array(v) for v in ([0.1, 0.1, -0.1], [-0.1, -0.15, 0.05], [0.1, -0.1, -0.1])]


@pytest.fixture(scope="module")
def sim():
    return make_sim()


@pytest.mark.parametrize("mode", [CAREFUL, NOT_CAREFUL], ids=lambda m: m.name)
def test_reaches_targets_within_5mm_and_careful_stays_upright(sim, mode):
    for off in OFFSETS:
        sim.scene.reset(sim.data)
        start, _ = sim.tool()
        traj = point_to_point(start, start + off, GRASP_ROT, mode)
        ctrl = QPController(sim.dyn, mode, q_posture=sim.q)
        log = sim.run(ctrl, lambda t: traj(t)[0], int((traj.duration + 0.4) * 1000))
        pos, _ = sim.tool()
        assert np.linalg.norm(pos - (start + off)) < 5e-3
        assert log["fallback"] == 0
        if mode.hold_orientation:
            assert log["tilt"][-1] < 2.0
            assert log["tilt"].max() < 3.0  # tilt bound through the whole motion


def test_random_targets_respect_torque_and_joint_limits(sim):
    rng = np.random.default_rng(3)
    sim.scene.reset(sim.data)
    ctrl = QPController(sim.dyn, NOT_CAREFUL, q_posture=sim.q)
    centre, _ = sim.tool()
    targets = [centre + rng.uniform([-0.4, -0.5, -0.4], [0.3, 0.5, 0.4]) for _ in range(6)]  # some unreachable
    log = sim.run(ctrl, lambda t: TaskTarget(pos=targets[min(int(t / 0.4), 5)]), 2400)
    tau_max = sim.dyn.tau_max
    assert np.all(np.abs(log["tau"]) <= tau_max + 1e-9)
    assert np.all(log["q"] >= sim.dyn.q_min) and np.all(log["q"] <= sim.dyn.q_max)
    assert log["fallback"] == 0


def test_nan_target_triggers_fallback_not_exception(sim):
    sim.scene.reset(sim.data)
    ctrl = QPController(sim.dyn, CAREFUL, q_posture=sim.q)
    out = ctrl.step(sim.q, sim.qd, TaskTarget(pos=np.full(3, np.nan)))
    assert out.fallback and ctrl.n_fallbacks == 1
    assert np.all(np.isfinite(out.tau)) and np.all(np.abs(out.tau) <= sim.dyn.tau_max)
    out = ctrl.step(np.full(7, np.nan), sim.qd, TaskTarget(pos=np.zeros(3)))
    assert out.fallback and np.all(out.tau == 0.0)
    # and the controller recovers on the next good step
    pos, rot = sim.tool()
    assert not ctrl.step(sim.q, sim.qd, TaskTarget(pos=pos, rot=rot)).fallback


def test_torque_limits_too_low_for_gravity_trigger_fallback(sim):
    sim.scene.reset(sim.data)
    # 0.5 N m cannot hold the arm, and the (tiny) speed limits forbid letting it fall: infeasible.
    ctrl = QPController(sim.dyn, CAREFUL, q_posture=sim.q, tau_max=np.full(7, 0.5), qd_max=np.full(7, 1e-3))
    pos, rot = sim.tool()
    log = sim.run(ctrl, lambda t: TaskTarget(pos=pos, rot=rot), 20)
    assert log["fallback"] > 0 and ctrl.n_fallbacks == log["fallback"]
    assert np.all(np.abs(log["tau"]) <= 0.5 + 1e-12)


def test_mode_switch_and_posture_are_settable(sim):
    sim.scene.reset(sim.data)
    ctrl = QPController(sim.dyn, CAREFUL, q_posture=sim.q)
    pos, rot = sim.tool()
    a = ctrl.step(sim.q, sim.qd, TaskTarget(pos=pos + 0.05, rot=rot))
    ctrl.set_mode(NOT_CAREFUL)
    assert ctrl.params is NOT_CAREFUL
    b = ctrl.step(sim.q, sim.qd, TaskTarget(pos=pos + 0.05, rot=rot))
    assert not np.allclose(a.qdd, b.qdd)  # higher position gains, orientation left free
    ctrl.q_posture = sim.q + 0.1
    np.testing.assert_array_equal(ctrl.q_posture, sim.q + 0.1)
    with pytest.raises(ValueError, match="posture"):
        ctrl.set_posture(np.full(7, np.nan))
