"""robot/qp/controller.py: the QP controller in real MuJoCo physics (mj_step at 1 kHz with its torques)."""

import mujoco
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from proxsuite import proxqp

from _robot_sim import make_sim
from carefulness.robot.model import TIMESTEP
from carefulness.robot.qp.controller import BOX_QP, UNCONSTRAINED, QPController, TaskTarget
from carefulness.robot.qp.limits import acceleration_bounds
from carefulness.robot.qp.tasks import task_acceleration, torque_hessian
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
        log = sim.run(ctrl, lambda t: traj(t)[0], round((traj.duration + 0.4) / TIMESTEP))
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


def _paper_qp(ctrl: QPController, q, qd, target: TaskTarget, hold: bool) -> np.ndarray:
    """The paper's QP over X = [qdd, tau] (equations of motion as equalities), from the reference formulas,
    solved by ProxSuite to 1e-10: the oracle for the controller's 7-variable QP."""
    mode, dyn = ctrl.params, ctrl.dyn
    t = dyn.terms(q, qd)
    xdd = task_acceleration(mode, t, target, hold)
    W = np.array([mode.w_pos] * 3 + ([mode.w_rot] * 3 if hold else [mode.w_rot_free] * 3))
    if not hold:
        xdd[3:] = -mode.kd_rot_free * t.vel[3:]
    r = t.Jdqd - xdd
    qdd_post = mode.kp_posture * (ctrl.q_posture - q) - mode.kd("posture") * qd
    H = np.zeros((14, 14))
    H[:7, :7] = 2 * t.J.T @ np.diag(W) @ t.J + 2 * mode.w_posture * np.eye(7)
    H[7:, 7:] = torque_hessian(mode)
    g = np.concatenate([2 * t.J.T @ (W * r) - 2 * mode.w_posture * qdd_post, np.zeros(7)])
    A = np.hstack([t.M, -np.eye(7)])
    b = -(t.h + dyn.damping * qd)
    lo, hi = acceleration_bounds(q, qd, ctrl.q_min, ctrl.q_max, ctrl.qd_max, horizon=ctrl.horizon,
                                 vel_horizon=ctrl.vel_horizon)
    qp = proxqp.dense.QP(14, 7, 0, True)
    qp.settings.eps_abs, qp.settings.eps_rel, qp.settings.max_iter = 1e-10, 0.0, 100000
    qp.init(H, g, A, b, None, None, None, np.concatenate([lo, -ctrl.tau_max]), np.concatenate([hi, ctrl.tau_max]))
    qp.solve()
    assert qp.results.info.status == proxqp.QPSolverOutput.PROXQP_SOLVED
    return qp.results.x


@pytest.mark.parametrize("mode", [CAREFUL, NOT_CAREFUL], ids=lambda m: m.name)
def test_the_7_variable_qp_is_the_papers_qp(sim, mode):
    """Torques eliminated through the equations of motion, the unconstrained shortcut and ProxSuite's
    7-variable solve give the paper's 14-variable QP's solution, with and without active bounds."""
    rng = np.random.default_rng(11)
    dyn = sim.dyn
    seen = set()
    for k in range(40):
        # near the joint limits and fast (bounds active), or mid-range (none active)
        scale = (0.3, 0.97)[k % 2]
        q = scale * rng.uniform(dyn.q_min, dyn.q_max)
        qd = (0.3, 0.95)[k % 2] * rng.uniform(-dyn.qd_max, dyn.qd_max)
        sim.scene.reset(sim.data, q)
        pos, rot = sim.tool()
        target = TaskTarget(pos=pos + rng.uniform(-0.05, 0.05, 3), vel=rng.uniform(-0.3, 0.3, 3), rot=rot,
                            orientation_required=bool(k % 3 == 0))
        hold = mode.hold_orientation or target.orientation_required
        ref = _paper_qp(QPController(dyn, mode, q_posture=q + 0.1), q, qd, target, hold)
        for first in (True, False):
            ctrl = QPController(dyn, mode, q_posture=q + 0.1, box_first=first, eps_abs=1e-9)
            for _ in range(2):  # the second step starts from the first one's active set
                out = ctrl.step(q, qd, target)
                assert not out.fallback
                seen.add(out.status)
                np.testing.assert_allclose(out.qdd, ref[:7], atol=1e-5 * max(1.0, np.abs(ref[:7]).max()))
                np.testing.assert_allclose(out.tau, np.clip(ref[7:], -dyn.tau_max, dyn.tau_max), atol=1e-4)
                assert np.all(np.abs(out.tau) <= dyn.tau_max)
    assert seen == {UNCONSTRAINED, BOX_QP, "PROXQP_SOLVED"}  # every path was exercised


def test_box_qp_steps_skip_proxsuite_and_torque_bounds_use_it(sim):
    q = np.array([0.2, 0.4, -0.2, -1.2, 0.3, 0.8, 0.1])  # mid-range, at rest, holding its pose: no bound active
    sim.scene.reset(sim.data, q)
    pos, rot = sim.tool()
    hold = TaskTarget(pos=pos, rot=rot)
    ctrl = QPController(sim.dyn, CAREFUL, q_posture=q)
    out = ctrl.step(q, np.zeros(7), hold)
    assert out.status == UNCONSTRAINED and out.iterations == 0
    assert (ctrl.n_unconstrained, ctrl.n_box_qp, ctrl.n_proxsuite, ctrl.n_steps) == (1, 0, 0, 1)
    # joint 1 just beyond its speed limit: the bound that brakes it is active, the box QP solves the step
    # (its torques are far inside the limits), exactly on the bound and equal to ProxSuite's solution
    fast = np.zeros(7)
    fast[0] = 1.3 * sim.dyn.qd_max[0]
    out = ctrl.step(q, fast, hold)
    assert out.status == BOX_QP and (ctrl.n_box_qp, ctrl.n_proxsuite) == (1, 0)
    assert out.qdd[0] == pytest.approx((ctrl.qd_max[0] - fast[0]) / ctrl.vel_horizon)
    never = QPController(sim.dyn, CAREFUL, q_posture=q, box_first=False, eps_abs=1e-10)
    ref = never.step(q, fast, hold)
    assert ref.status == "PROXQP_SOLVED" and never.n_proxsuite == 1 and never.n_box_qp == 0
    np.testing.assert_allclose(out.qdd, ref.qdd, atol=1e-6)
    np.testing.assert_allclose(out.tau, ref.tau, atol=1e-5)
    # torque limits below what holding against gravity takes: the box QP's torques violate them, ProxSuite
    # solves the whole QP and its torques stay within them
    tau_g = np.abs(QPController(sim.dyn, CAREFUL, q_posture=q).step(q, np.zeros(7), hold).tau)
    weak = QPController(sim.dyn, CAREFUL, q_posture=q, tau_max=np.maximum(0.5 * tau_g, 0.1))
    out = weak.step(q, np.zeros(7), hold)
    assert out.status == "PROXQP_SOLVED" and weak.n_proxsuite == 1 and not out.fallback
    assert np.all(np.abs(out.tau) <= weak.tau_max + 1e-9)
    again = weak.step(q, np.zeros(7), hold)  # the box QP is tried again first, and ProxSuite warm-started
    assert again.status == "PROXQP_SOLVED" and weak.n_proxsuite == 2


def test_a_joint_beyond_its_limit_is_solved_by_proxsuite_not_the_box_qp(sim):
    # Its acceleration interval collapses onto the braking bound, which mju_boxQP refuses (it needs upper >
    # lower): the step goes to ProxSuite, and brakes the joint back towards its range.
    q = np.array([0.2, 0.4, -0.2, -1.2, 0.3, 0.8, 0.1])
    sim.scene.reset(sim.data, q)
    pos, rot = sim.tool()
    ctrl = QPController(sim.dyn, CAREFUL, q_posture=q)
    beyond = q.copy()
    beyond[3] = ctrl.q_max[3] + 0.2
    out = ctrl.step(beyond, np.zeros(7), TaskTarget(pos=pos, rot=rot))
    assert out.status == "PROXQP_SOLVED" and not out.fallback and ctrl.n_proxsuite == 1
    assert np.all(np.isfinite(out.tau)) and np.all(np.abs(out.tau) <= ctrl.tau_max + 1e-9)
    assert out.qdd[3] < 0


@settings(max_examples=300, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), scale=st.floats(-2.0, 3.0))
def test_mju_box_qp_answers_inside_its_box(seed: int, scale: float) -> None:
    # The controller checks only the torques of the box QP's answer (QPController.step): it relies on
    # mju_boxQP returning accelerations inside their bounds, for any convex QP and warm start.
    rng = np.random.default_rng(seed)
    a = rng.normal(size=(7, 7))
    H = a @ a.T + 1e-3 * np.eye(7)
    g = rng.normal(size=7) * 10.0**scale
    lo, hi = -rng.uniform(0.0, 5.0, 7), rng.uniform(0.0, 5.0, 7)
    x = rng.uniform(lo, hi) if seed % 2 else rng.normal(size=7) * 10.0  # warm start inside or anywhere
    n_free = mujoco.mju_boxQP(x, np.zeros((7, 14)), None, H, g, lo, hi)
    assert n_free >= 0
    assert np.all(x >= lo) and np.all(x <= hi)
