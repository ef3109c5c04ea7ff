"""Joint limits as bounds of the QP: acceleration bounds from the position and speed limits, and the torque box.

The QP's variables are ``X = [qdd (7), tau (7)]`` (rad/s^2, N m); both limits
here are box bounds on them. :func:`acceleration_bounds` is the reference
formula; :class:`AccelerationBounds` computes the same bounds in the control
loop as one linear map of the state (same numbers up to rounding, and
exactly the reference where the bounds (nearly) cross). Joint angles [rad],
speeds [rad/s], horizons [s], torques [N m]. No I/O.
"""

from __future__ import annotations

import numpy as np

__all__ = ["AccelerationBounds", "TorqueBox", "acceleration_bounds"]


def acceleration_bounds(
    q: np.ndarray,
    qd: np.ndarray,
    q_min: np.ndarray,
    q_max: np.ndarray,
    qd_max: np.ndarray,
    *,
    horizon: float = 0.05,
    vel_horizon: float = 0.01,
) -> tuple[np.ndarray, np.ndarray]:
    """Joint acceleration bounds [rad/s^2] that keep the joints in their position and speed limits.

    Position: ``q + qd T + 0.5 qdd T^2`` must stay in ``[q_min, q_max]`` over the
    horizon ``T`` [s], so ``qdd <= 2 (q_max - q - qd T) / T^2`` (and likewise
    below). Velocity: ``qd + qdd T_v`` must stay in ``[-qd_max, qd_max]`` over
    ``T_v`` [s]. Where the bounds cross (a joint already beyond a limit), the
    interval collapses onto the bound that brakes towards the admissible set.
    """
    T2 = horizon * horizon
    lo_p = 2.0 * (q_min - q - qd * horizon) / T2
    hi_p = 2.0 * (q_max - q - qd * horizon) / T2
    lo_v = (-qd_max - qd) / vel_horizon
    hi_v = (qd_max - qd) / vel_horizon
    lo = np.maximum(lo_p, lo_v)
    hi = np.minimum(hi_p, hi_v)
    crossed = lo > hi
    if np.any(crossed):
        mid = np.where(hi_p < lo_v, hi_p, lo)  # prefer the position bound when they conflict
        lo = np.where(crossed, np.minimum(mid, hi), lo)
        hi = np.where(crossed, lo, hi)
    return lo, hi


class AccelerationBounds:
    """:func:`acceleration_bounds` for the control loop: one matrix-vector product of the state ``w = [q, qd, 1]``.

    The four bounds (position lower, position upper, velocity lower, velocity
    upper; 7 rows each) are linear in ``w``, so ``K (42, 15) w`` gives them all
    at once, plus two gaps used to detect crossing bounds: position upper
    minus velocity lower, and velocity upper minus position lower (the other
    two pairs cannot cross). Where a gap is below 1e-6 rad/s^2 (a joint at or
    beyond a limit; rare) the reference :func:`acceleration_bounds` is used.

    Parameters: ``q_min``, ``q_max`` (7,) [rad] (already including any margin),
    ``qd_max`` (7,) [rad/s], ``horizon`` and ``vel_horizon`` [s].
    """

    def __init__(
        self, q_min: np.ndarray, q_max: np.ndarray, qd_max: np.ndarray, *, horizon: float, vel_horizon: float
    ) -> None:
        self.q_min, self.q_max, self.qd_max = q_min, q_max, qd_max
        self.horizon, self.vel_horizon = horizon, vel_horizon
        k, tv = 2.0 / (horizon * horizon), 1.0 / vel_horizon
        K = np.zeros((28, 15))
        eye = np.eye(7)
        for i, (lim, pos) in enumerate(((q_min, True), (q_max, True), (-qd_max, False), (qd_max, False))):
            rows = K[7 * i:7 * i + 7]
            if pos:
                rows[:, :7] = -k * eye
                rows[:, 7:14] = -k * horizon * eye
                rows[:, 14] = k * lim
            else:
                rows[:, 7:14] = -tv * eye
                rows[:, 14] = tv * lim
        self._K = np.vstack([K, K[7:14] - K[14:21], K[21:28] - K[0:7]])
        self._S = np.zeros(42)
        self._S_plo, self._S_phi, self._S_vlo, self._S_vhi = (self._S[7 * i:7 * i + 7] for i in range(4))
        self._S_gap = self._S[28:]

    def update(self, w: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> bool:
        """Write the bounds at the state ``w = [q (7), qd (7), 1]`` into ``lo``, ``hi`` (7,) [rad/s^2].

        Returns whether every interval is open (``hi > lo``): False where a joint
        at or beyond a limit collapsed its interval onto one value (a box QP
        solver that needs ``hi > lo``, as ``mju_boxQP`` does, cannot take it).
        """
        self._K.dot(w, out=self._S)
        np.maximum(self._S_plo, self._S_vlo, out=lo)
        np.minimum(self._S_phi, self._S_vhi, out=hi)
        gap = self._S_gap
        if gap[gap.argmin()] < 1e-6:  # rare: (nearly) crossed, a joint beyond a limit; use the reference
            lo_r, hi_r = acceleration_bounds(
                w[:7], w[7:14], self.q_min, self.q_max, self.qd_max, horizon=self.horizon,
                vel_horizon=self.vel_horizon,
            )
            lo[:], hi[:] = lo_r, hi_r
            return bool(np.all(hi > lo))
        return True  # each gap is at least 1e-6 and the other pairs cannot cross: every interval is open


class TorqueBox:
    """The data-sheet torque limits ``-tau_max <= tau <= tau_max`` [N m] (7,): the QP's bounds on ``tau``."""

    def __init__(self, tau_max: np.ndarray) -> None:
        self.upper = np.array(tau_max, dtype=float)
        self.lower = -self.upper

    def clip(self, tau: np.ndarray) -> np.ndarray:
        """A new array: ``tau`` [N m] clipped into the box."""
        out = np.maximum(tau, self.lower)
        np.minimum(out, self.upper, out=out)
        return out
