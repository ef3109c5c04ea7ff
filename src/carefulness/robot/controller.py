"""Torque control of the arm as one dense QP per step (paper Eq. 4 to 7), solved by ProxSuite.

Decision variables ``X = [qdd (7), tau (7)]`` (rad/s^2, N m).

- Equality (equations of motion): ``M(q) qdd - tau = -(h(q, qd) + D qd)``,
  with ``h`` the bias forces and ``D`` the joint damping of the MJCF (MuJoCo
  applies ``-D qd`` as a passive force, so the controller adds it back).
- Box on ``tau``: the data-sheet torque limits ``[-tau_max, tau_max]``.
- Box on ``qdd``: joint position and velocity limits turned into acceleration
  bounds for this step (see :func:`acceleration_bounds`).
- Objective: ``|W (J qdd + Jdot qd - xdd*)|^2 + w_post |qdd - qdd_post|^2 + w_tau |tau|^2``,
  the task acceleration ``xdd* = Kp (x_d - x) + Kd (xd_d - xd) + xdd_d``
  (paper Eq. 7). Position error in the world frame; orientation error
  ``log3(R_d R^T)`` (world frame, rad). ``qdd_post = Kp_post (q_post - q) - Kd_post qd``.

Two modes (:class:`ModeParams`): *careful* tracks the 6-D pose (position and
the gripper held at its upright grasp orientation) with lower gains; *not
careful* tracks the position only, with higher gains (its rotational gains
apply only to targets flagged ``orientation_required``, e.g. while grasping).

When the QP fails (status not solved, non-finite result or input) the
controller returns a defined fallback: gravity compensation plus joint damping
``tau = g(q) - K_fb qd``, clipped to the torque limits (zero torque when even
``q`` is not finite). Fallbacks are counted in :attr:`QPController.n_fallbacks`.

No I/O here.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from carefulness.robot.dynamics import ArmDynamics, DynTerms

__all__ = [
    "CAREFUL",
    "NOT_CAREFUL",
    "ControlOutput",
    "ModeParams",
    "QPController",
    "TaskTarget",
    "acceleration_bounds",
    "tilt_deg",
]

_SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED


@dataclass(frozen=True)
class ModeParams:
    """Gains and weights of one handling mode (SI units).

    ``kp_*`` [1/s^2], ``kd_*`` [1/s] (default: critically damped, ``2 sqrt(kp)``);
    ``hold_orientation`` adds the 3 rotational rows to the task;
    ``duration_scale`` stretches the task layer's motion durations.
    """

    name: str = "careful"
    kp_pos: float = 100.0
    kd_pos: float | None = None
    kp_rot: float = 100.0
    kd_rot: float | None = None
    hold_orientation: bool = True
    w_pos: float = 1.0
    w_rot: float = 1.0
    w_posture: float = 1e-3
    kp_posture: float = 10.0
    kd_posture: float | None = None
    w_tau: float = 1e-7
    duration_scale: float = 1.6

    def __post_init__(self) -> None:
        for k in ("kp_pos", "kp_rot", "w_pos", "w_rot", "w_posture", "kp_posture", "w_tau", "duration_scale"):
            if not np.isfinite(getattr(self, k)) or getattr(self, k) < 0:
                raise ValueError(f"ModeParams.{k} must be a finite non-negative number, got {getattr(self, k)!r}")

    def kd(self, which: str) -> float:
        """Damping gain for ``which`` in {"pos", "rot", "posture"} (critically damped if unset)."""
        kd = getattr(self, f"kd_{which}")
        return float(kd) if kd is not None else 2.0 * float(np.sqrt(getattr(self, f"kp_{which}")))


CAREFUL = ModeParams()
NOT_CAREFUL = ModeParams(
    name="not_careful", kp_pos=400.0, kp_rot=100.0, hold_orientation=False, duration_scale=1.0
)


@dataclass(frozen=True)
class TaskTarget:
    """Desired tool-frame motion, world frame: position [m], velocity [m/s], acceleration [m/s^2];
    orientation (3, 3) with angular velocity [rad/s] and acceleration [rad/s^2] (None: no orientation task)."""

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    acc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    rot: np.ndarray | None = None
    ang_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))
    ang_acc: np.ndarray = field(default_factory=lambda: np.zeros(3))
    #: Hold ``rot`` even in a mode that leaves the orientation free (e.g. while grasping).
    orientation_required: bool = False


@dataclass(frozen=True)
class ControlOutput:
    """One control step: ``tau`` (7,) [N m] to apply, ``qdd`` (7,) [rad/s^2] planned,
    solver ``status`` (a proxsuite status name, or ``"invalid_input"``), ``fallback`` (True if
    the fallback law was used), QP time ``solve_time_us`` [us], ``iterations``, and
    ``terms_time_us`` [us] spent in Pinocchio."""

    tau: np.ndarray
    qdd: np.ndarray
    status: str
    fallback: bool
    solve_time_us: float
    iterations: int
    terms_time_us: float = 0.0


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


def tilt_deg(rot: np.ndarray, up_tool: np.ndarray) -> float:
    """Angle [deg] between the tool axis ``up_tool`` (tool frame), mapped to the world, and world z."""
    u = rot @ up_tool
    return float(np.degrees(np.arccos(np.clip(u[2] / np.linalg.norm(u), -1.0, 1.0))))


class QPController:
    """Inverse-dynamics QP controller for the 7-DoF arm.

    Parameters
    ----------
    dynamics:
        The Pinocchio arm model (with the payload on link7).
    params:
        Handling mode (:data:`CAREFUL` or :data:`NOT_CAREFUL`, or your own).
    dt:
        Control period [s].
    q_posture:
        Posture the null-space term pulls towards [rad] (default: mid-range, i.e. zeros).
    qd_max, tau_max:
        Joint speed [rad/s] and torque [N m] limits (default: from the MJCF).
    limit_margin:
        Distance [rad] kept from the joint position limits.
    fallback_damping:
        ``K_fb`` [N m s/rad] of the fallback law.
    max_iter:
        ProxSuite iteration cap per solve.
    """

    def __init__(
        self,
        dynamics: ArmDynamics,
        params: ModeParams = CAREFUL,
        *,
        dt: float = 0.001,
        q_posture: np.ndarray | None = None,
        qd_max: np.ndarray | None = None,
        tau_max: np.ndarray | None = None,
        limit_margin: float = 0.05,
        fallback_damping: float = 5.0,
        horizon: float = 0.05,
        vel_horizon: float = 0.01,
        max_iter: int = 200,
        eps_abs: float = 1e-7,
    ) -> None:
        self.dyn = dynamics
        self.params = params
        self.dt = dt
        self.q_posture = np.zeros(7) if q_posture is None else np.asarray(q_posture, float).copy()
        self.qd_max = dynamics.qd_max.copy() if qd_max is None else np.asarray(qd_max, float)
        self.tau_max = dynamics.tau_max.copy() if tau_max is None else np.asarray(tau_max, float)
        self.q_min = dynamics.q_min + limit_margin
        self.q_max = dynamics.q_max - limit_margin
        self.fallback_damping = fallback_damping
        self.horizon = horizon
        self.vel_horizon = vel_horizon
        self.max_iter = max_iter
        self.eps_abs = eps_abs
        self.n_fallbacks = 0
        self.n_steps = 0
        self._qp: proxqp.dense.QP | None = None
        self._A = np.zeros((7, 14))
        self._A[:, 7:] = -np.eye(7)
        self._H = np.zeros((14, 14))
        self._g = np.zeros(14)
        self._lb = np.zeros(14)
        self._ub = np.zeros(14)

    def set_mode(self, params: ModeParams) -> None:
        """Switch handling mode (gains, weights, orientation task)."""
        self.params = params

    def set_posture(self, q_posture: np.ndarray) -> None:
        """Set the posture [rad] of the null-space term."""
        self.q_posture = np.asarray(q_posture, float).copy()

    def _new_qp(self) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(14, 7, 0, True)
        # On proxsuite 0.8 the warm-start option must be set before init.
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.verbose = False
        return qp

    def task_acceleration(self, t: DynTerms, target: TaskTarget, q_rot: bool) -> np.ndarray:
        """``xdd*`` (6,): paper Eq. 7, position rows then orientation rows (world frame)."""
        p = self.params
        xdd = np.zeros(6)
        xdd[:3] = p.kp_pos * (target.pos - t.pos) + p.kd("pos") * (target.vel - t.vel[:3]) + target.acc
        if q_rot and target.rot is not None:
            e_rot = pin.log3(target.rot @ t.rot.T)
            xdd[3:] = p.kp_rot * e_rot + p.kd("rot") * (target.ang_vel - t.vel[3:]) + target.ang_acc
        return xdd

    def fallback_torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Gravity compensation plus damping, clipped to the torque limits; never NaN."""
        if not np.all(np.isfinite(q)):
            return np.zeros(7)
        g = pin.computeGeneralizedGravity(self.dyn.model, self.dyn.data, q)
        qd = np.where(np.isfinite(qd), qd, 0.0)
        tau = g - self.fallback_damping * qd
        tau = np.where(np.isfinite(tau), tau, 0.0)
        return np.clip(tau, -self.tau_max, self.tau_max)

    def _fallback(self, q, qd, status: str, t_solve: float, iters: int, t_terms: float) -> ControlOutput:
        self.n_fallbacks += 1
        self._qp = None  # the next step starts the QP afresh (no warm start from a failed solve)
        return ControlOutput(self.fallback_torque(q, qd), np.zeros(7), status, True, t_solve, iters, t_terms)

    def step(self, q: np.ndarray, qd: np.ndarray, target: TaskTarget) -> ControlOutput:
        """Solve one control step at state ``(q, qd)`` for ``target``; never raises on bad numbers."""
        self.n_steps += 1
        q = np.asarray(q, float)
        qd = np.asarray(qd, float)
        t0 = time.perf_counter()
        if not (np.all(np.isfinite(q)) and np.all(np.isfinite(qd))):
            return self._fallback(q, qd, "invalid_input", 0.0, 0, 0.0)
        t = self.dyn.terms(q, qd)
        t1 = time.perf_counter()
        t_terms = (t1 - t0) * 1e6
        p = self.params
        hold = target.rot is not None and (p.hold_orientation or target.orientation_required)
        xdd = self.task_acceleration(t, target, hold)
        w = np.array([p.w_pos] * 3 + [p.w_rot if hold else 0.0] * 3)
        if not (np.all(np.isfinite(xdd)) and np.all(np.isfinite(self.q_posture))):
            return self._fallback(q, qd, "invalid_input", 0.0, 0, t_terms)
        Jw = t.J * w[:, None]
        qdd_post = p.kp_posture * (self.q_posture - q) - p.kd("posture") * qd
        H, g = self._H, self._g
        H[:7, :7] = 2.0 * (t.J.T @ Jw)
        H[:7, :7] += 2.0 * p.w_posture * np.eye(7)
        H[7:, 7:] = 2.0 * p.w_tau * np.eye(7)
        g[:7] = 2.0 * (Jw.T @ (t.Jdqd - xdd)) - 2.0 * p.w_posture * qdd_post
        g[7:] = 0.0
        A = self._A
        A[:, :7] = t.M
        b = -(t.h + t.damping * qd)
        lo, hi = acceleration_bounds(
            q, qd, self.q_min, self.q_max, self.qd_max, horizon=self.horizon, vel_horizon=self.vel_horizon
        )
        self._lb[:7], self._ub[:7] = lo, hi
        self._lb[7:], self._ub[7:] = -self.tau_max, self.tau_max
        try:
            if self._qp is None:
                self._qp = self._new_qp()
                self._qp.init(H, g, A, b, None, None, None, self._lb, self._ub)
            else:
                self._qp.update(H, g, A, b, None, None, None, self._lb, self._ub)
            self._qp.solve()
        except (RuntimeError, ValueError) as exc:  # proxsuite rejects malformed data
            return self._fallback(q, qd, f"error: {exc}", (time.perf_counter() - t1) * 1e6, 0, t_terms)
        t_solve = (time.perf_counter() - t1) * 1e6
        res = self._qp.results
        status = res.info.status
        x = res.x
        iters = int(res.info.iter)
        if status != _SOLVED or not np.all(np.isfinite(x)):
            return self._fallback(q, qd, status.name, t_solve, iters, t_terms)
        tau = np.clip(x[7:], -self.tau_max, self.tau_max)
        return ControlOutput(tau, x[:7].copy(), status.name, False, t_solve, iters, t_terms)
