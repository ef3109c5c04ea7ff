"""Torque control of the arm as one dense QP per step (paper Eq. 4 to 7), solved by ProxSuite.

Decision variables ``X = [qdd (7), tau (7)]`` (rad/s^2, N m); joint space of
the 7 arm joints, task space in the world frame at the tool frame.

- Equality (equations of motion): ``M(q) qdd - tau = -(h(q, qd) + D qd)``,
  with ``h`` the bias forces and ``D`` the joint damping of the MJCF (MuJoCo
  applies ``-D qd`` as a passive force, so the controller adds it back).
- Box on ``tau``: the data-sheet torque limits (:class:`~carefulness.robot.qp.limits.TorqueBox`).
- Box on ``qdd``: joint position and speed limits turned into acceleration
  bounds for this step (:class:`~carefulness.robot.qp.limits.AccelerationBounds`).
- Objective: the end-effector task (paper Eq. 7), the posture task and the
  torque regularisation of :mod:`carefulness.robot.qp.tasks`, with the gains
  and weights of the handling mode (:class:`~carefulness.robot.modes.ModeParams`).

When the QP fails (status not solved, non-finite result or input) the
controller returns a defined fallback: gravity compensation plus joint damping
``tau = g(q) - K_fb qd``, clipped to the torque limits (zero torque when even
``q`` is not finite). Fallbacks are counted in :attr:`QPController.n_fallbacks`.

No I/O here.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from carefulness.errors import RobotModelError
from carefulness.robot.dynamics import ArmDynamics
from carefulness.robot.modes import CAREFUL, ModeParams
from carefulness.robot.qp.limits import AccelerationBounds, TorqueBox
from carefulness.robot.qp.tasks import Objective, TaskTarget, torque_hessian

__all__ = ["ControlOutput", "QPController", "TaskTarget"]

_SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
_SOLVED_NAME = _SOLVED.name
# Looked up once (the control step runs at 1 kHz; module attribute lookups add up).
_perf = time.perf_counter
_isfinite = math.isfinite
_multiply, _maximum, _minimum = np.multiply, np.maximum, np.minimum
#: Number of arm joints (and of each of the QP's variable blocks qdd, tau).
_N = 7


@dataclass(slots=True)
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


class QPController:
    """Inverse-dynamics QP controller for the 7-DoF arm.

    Parameters
    ----------
    dynamics:
        The Pinocchio arm model (with the payload on link7).
    params:
        Handling mode (:data:`~carefulness.robot.modes.CAREFUL`,
        :data:`~carefulness.robot.modes.NOT_CAREFUL`, or from the config).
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
    horizon, vel_horizon:
        Look-ahead [s] of the position and speed limits (:func:`~carefulness.robot.qp.limits.acceleration_bounds`).
    max_iter:
        ProxSuite iteration cap per solve.
    eps_abs:
        ProxSuite absolute tolerance (primal and dual residuals).

    Speed: one Pinocchio pass per step (:meth:`ArmDynamics.compute`), the QP
    data (``H``, ``g``, ``A``, ``b``, box bounds) live in preallocated arrays
    updated in place, and the ProxSuite dense QP (14 variables, 7 equalities,
    native box constraints on all 14 variables, no general inequalities) is
    created once and warm-started from the previous solution.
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
        eps_abs: float = 1e-6,
    ) -> None:
        self.dyn = dynamics
        self.dt = dt
        self.qd_max = dynamics.qd_max.copy() if qd_max is None else np.asarray(qd_max, float).copy()
        self.tau_max = dynamics.tau_max.copy() if tau_max is None else np.asarray(tau_max, float).copy()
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
        self._x: np.ndarray | None = None  # the solver's live solution vector and info (cached per QP object)
        self._info = None
        # The QP's data, preallocated and updated in place, with named views of the blocks of X = [qdd, tau].
        n = _N
        self._H = np.zeros((2 * n, 2 * n))
        self._H_qdd, self._H_tau = self._H[:n, :n], self._H[n:, n:]
        self._H_qdd_buf = np.zeros((n, n))
        self._g = np.zeros(2 * n)  # the tau part stays zero
        self._g_qdd = self._g[:n]
        self._A = np.zeros((n, 2 * n))  # equations of motion [M, -I]
        self._A_M = self._A[:, :n]
        self._A[:, n:] = -np.eye(n)
        self._b = np.zeros(n)
        self._neg_damping = -np.asarray(dynamics.damping, float)
        self._lb = np.zeros(2 * n)
        self._ub = np.zeros(2 * n)
        self._lb_qdd, self._ub_qdd = self._lb[:n], self._ub[:n]
        self._torque_box = TorqueBox(self.tau_max)
        self._lb[n:], self._ub[n:] = self._torque_box.lower, self._torque_box.upper
        self._accel_bounds = AccelerationBounds(
            self.q_min, self.q_max, self.qd_max, horizon=horizon, vel_horizon=vel_horizon
        ).update
        self._obj = obj = Objective()
        # The objective's arrays and the task's update, looked up once for the loop.
        self._ee_update, self._ee_vel = obj.ee.update, obj.ee.velocity_out
        self._y, self._yq, self._yqd, self._yw = obj.y, obj.q, obj.qd, obj.w
        self._F, self._Ft, self._Lt = obj.F, obj.Ft, obj.Lt
        self._tau_lo, self._tau_hi = self._torque_box.lower, self._torque_box.upper
        self._ones_x = np.ones(2 * n)
        self._ones_y = np.ones(obj.y.size)
        self.set_posture(np.zeros(n) if q_posture is None else q_posture)
        self.params = params

    # -- configuration ------------------------------------------------------------------------------
    @property
    def params(self) -> ModeParams:
        """The handling mode; setting it recomputes the per-mode constants."""
        return self._params

    @params.setter
    def params(self, params: ModeParams) -> None:
        self._params = params
        self._obj.set_params(params)
        self._H_tau[...] = torque_hessian(params)

    def set_mode(self, params: ModeParams) -> None:
        """Switch handling mode (gains, weights, orientation task)."""
        self.params = params

    def set_posture(self, q_posture: np.ndarray) -> None:
        """Set the posture [rad] of the null-space term (finite, 7 values)."""
        qp = np.array(q_posture, dtype=float).reshape(_N)
        if not np.all(np.isfinite(qp)):
            raise RobotModelError("the posture must be 7 finite joint angles [rad]")
        self._obj.posture.set_posture(qp)

    @property
    def q_posture(self) -> np.ndarray:
        """Posture [rad] of the null-space term (set it with :meth:`set_posture` or by assignment)."""
        return self._obj.posture.q_posture

    @q_posture.setter
    def q_posture(self, q_posture: np.ndarray) -> None:
        self.set_posture(q_posture)

    def _new_qp(self) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(2 * _N, _N, 0, True)
        # On proxsuite 0.8 the warm-start option must be set before init.
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.verbose = False
        qp.settings.compute_timings = False
        qp.settings.check_duality_gap = False
        return qp

    # -- fallback -----------------------------------------------------------------------------------
    def fallback_torque(self, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        """Gravity compensation plus damping [N m], clipped to the torque limits; never NaN."""
        if not np.all(np.isfinite(q)):
            return np.zeros(_N)
        g = pin.computeGeneralizedGravity(self.dyn.model, self.dyn.data, q)
        qd = np.where(np.isfinite(qd), qd, 0.0)
        tau = g - self.fallback_damping * qd
        tau = np.where(np.isfinite(tau), tau, 0.0)
        return self._torque_box.clip(tau)

    def _fallback(self, q: np.ndarray, qd: np.ndarray, status: str, t_solve: float, iters: int,
                  t_terms: float) -> ControlOutput:
        self.n_fallbacks += 1
        self._qp = None  # the next step starts the QP afresh (no warm start from a failed solve)
        return ControlOutput(self.fallback_torque(q, qd), np.zeros(_N), status, True, t_solve, iters, t_terms)

    # -- the control step ---------------------------------------------------------------------------
    def step(self, q: np.ndarray, qd: np.ndarray, target: TaskTarget) -> ControlOutput:
        """Solve one control step at state ``(q, qd)`` [rad, rad/s] for ``target``; never raises on bad numbers."""
        self.n_steps += 1
        t0 = _perf()
        yq, yqd = self._yq, self._yqd
        yq[:] = q  # the objective's state vector y holds (q, qd): every linear map below reads it
        yqd[:] = qd
        dyn = self.dyn
        # Pinocchio is NaN-safe (no exception, NaN out), so one finiteness test of y below covers (q, qd)
        # and the target. M goes straight into the equality matrix, J qd into the task's inputs.
        dyn.compute(yq, yqd, M_out=self._A_M, vel_out=self._ee_vel)
        t1 = _perf()
        t_terms = (t1 - t0) * 1e6
        self._ee_update(dyn, target)
        y = self._y
        if not _isfinite(y.dot(self._ones_y)):  # y = [sqrt(2 W) r, q, qd, 1]
            q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
            return self._fallback(q, qd, "invalid_input", 0.0, 0, t_terms if _isfinite(q.sum() + qd.sum())
                                  else 0.0)
        # Objective: H_qdd = F^T F, g_qdd = L^T y (see carefulness.robot.qp.tasks.Objective).
        self._Ft.dot(self._F, out=self._H_qdd_buf)
        self._H_qdd[...] = self._H_qdd_buf
        self._Lt.dot(y, out=self._g_qdd)
        # Equality: M qdd - tau = -(h + D qd).
        b = self._b
        _multiply(self._neg_damping, yqd, out=b)
        b -= dyn.h
        self._accel_bounds(self._yw, self._lb_qdd, self._ub_qdd)
        try:
            if self._qp is None:
                qp = self._new_qp()
                qp.init(self._H, self._g, self._A, b, None, None, None, self._lb, self._ub)
                self._qp = qp
                res = qp.results
                self._x, self._info = res.x, res.info  # live views, valid as long as qp
            else:
                qp = self._qp
                qp.update(self._H, self._g, self._A, b, None, None, None, self._lb, self._ub,
                          update_preconditioner=False)
            qp.solve()
        except (RuntimeError, ValueError) as exc:  # proxsuite rejects malformed data
            return self._fallback(yq.copy(), yqd.copy(), f"error: {exc}", (_perf() - t1) * 1e6, 0, t_terms)
        t_solve = (_perf() - t1) * 1e6
        info = self._info
        status = info.status
        x = self._x
        if status != _SOLVED or not _isfinite(x.dot(self._ones_x)):
            return self._fallback(yq.copy(), yqd.copy(), status.name, t_solve, int(info.iter), t_terms)
        tau = _maximum(x[_N:], self._tau_lo)  # the torque box (TorqueBox.clip, inline)
        _minimum(tau, self._tau_hi, out=tau)
        return ControlOutput(tau, x[:_N].copy(), _SOLVED_NAME, False, t_solve, int(info.iter), t_terms)
