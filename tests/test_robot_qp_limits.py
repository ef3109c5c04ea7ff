"""robot/qp/limits.py: acceleration bounds from the joint limits, and the torque box."""

import numpy as np

from carefulness.robot.qp.limits import AccelerationBounds, TorqueBox, acceleration_bounds


def test_acceleration_bounds_brake_before_limits():
    q_min, q_max, vmax = -np.ones(7), np.ones(7), np.full(7, 2.0)
    lo, hi = acceleration_bounds(np.zeros(7), np.zeros(7), q_min, q_max, vmax)
    assert np.all(lo < 0) and np.all(hi > 0)
    lo, hi = acceleration_bounds(np.full(7, 0.99), np.full(7, 1.0), q_min, q_max, vmax)
    assert np.all(hi < 0)  # moving towards the upper limit: must decelerate
    lo, hi = acceleration_bounds(np.full(7, 1.2), np.full(7, 1.0), q_min, q_max, vmax)  # beyond the limit
    assert np.all(lo <= hi)


def test_the_loop_bounds_equal_the_reference():
    rng = np.random.default_rng(0)
    q_min, q_max, vmax = -np.linspace(1.0, 2.0, 7), np.linspace(1.0, 2.0, 7), np.full(7, 1.5)
    fast = AccelerationBounds(q_min, q_max, vmax, horizon=0.05, vel_horizon=0.01)
    lo, hi = np.zeros(7), np.zeros(7)
    for scale in (0.5, 1.0, 1.3):  # inside, near and beyond the limits (the last crosses: the reference path)
        for _ in range(20):
            q, qd = scale * rng.uniform(q_min, q_max), scale * rng.uniform(-vmax, vmax)
            is_open = fast.update(np.concatenate([q, qd, [1.0]]), lo, hi)
            assert is_open == bool(np.all(hi > lo))
            lo_r, hi_r = acceleration_bounds(q, qd, q_min, q_max, vmax, horizon=0.05, vel_horizon=0.01)
            np.testing.assert_allclose(lo, lo_r, rtol=1e-9, atol=1e-6)
            np.testing.assert_allclose(hi, hi_r, rtol=1e-9, atol=1e-6)
            assert np.all(lo <= hi)


def test_torque_box_clips_into_the_limits():
    box = TorqueBox(np.array([10.0, 20.0]))
    np.testing.assert_array_equal(box.lower, [-10.0, -20.0])
    tau = np.array([15.0, -25.0])
    np.testing.assert_array_equal(box.clip(tau), [10.0, -20.0])
    np.testing.assert_array_equal(tau, [15.0, -25.0])  # a new array


def test_a_joint_beyond_its_limit_collapses_its_interval_and_says_so():
    q_min, q_max, vmax = -np.ones(7), np.ones(7), np.full(7, 1.5)
    fast = AccelerationBounds(q_min, q_max, vmax, horizon=0.05, vel_horizon=0.01)
    lo, hi = np.zeros(7), np.zeros(7)
    assert fast.update(np.concatenate([np.zeros(7), np.zeros(7), [1.0]]), lo, hi) and np.all(hi > lo)
    q = np.zeros(7)
    q[3] = 1.2  # 0.2 rad beyond its upper limit, at rest: only braking towards the limit is allowed
    assert not fast.update(np.concatenate([q, np.zeros(7), [1.0]]), lo, hi)
    assert lo[3] == hi[3] < 0 and np.all(np.delete(hi - lo, 3) > 0)
