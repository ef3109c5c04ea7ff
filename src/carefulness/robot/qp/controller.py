"""Torque control of the arm as one dense QP per step (paper Eq. 4 to 7): MuJoCo's box QP, then ProxSuite.

Decision variables: the joint accelerations ``qdd`` (7,) [rad/s^2] of the 7
arm joints; task space in the world frame at the tool frame. The paper's QP
over ``X = [qdd, tau]`` has the equations of motion as equalities,
``M(q) qdd - tau = -(h(q, qd) + D qd)`` (``h`` the bias forces, ``D`` the joint
damping of the MJCF, which MuJoCo applies as a passive force ``-D qd`` that
the controller adds back); they give ``tau = M qdd + c`` with ``c = h + D qd``,
so the torques are eliminated and the same QP has 7 variables:

- Objective: the end-effector task (paper Eq. 7), the posture task and the
  torque regularisation ``w_tau |M qdd + c|^2`` of
  :mod:`carefulness.robot.qp.tasks`, with the gains and weights of the handling
  mode (:class:`~carefulness.robot.modes.ModeParams`).
- Box on ``qdd``: joint position and speed limits turned into acceleration
  bounds for this step (:class:`~carefulness.robot.qp.limits.AccelerationBounds`).
- Inequality ``-tau_max - c <= M qdd <= tau_max - c``: the data-sheet torque
  limits (:class:`~carefulness.robot.qp.limits.TorqueBox`).

Solving: the QP without its torque inequality is a box-constrained QP, which
MuJoCo's ``mju_boxQP`` (a projected Newton method with a Cholesky factor of
the free subspace, written for MuJoCo's own MPC; already loaded for the
physics) solves in one call of about a microsecond, warm-started from the
last step's accelerations. When its solution also satisfies the torque
inequality it *is* the QP's solution (the QP is convex and the relaxation's
optimum is feasible for it, so it is optimal), and the step reports
``status == "unconstrained"`` (no bound active) or ``"box_qp"`` (acceleration
bounds active), with 0 ProxSuite iterations. Otherwise (a torque bound
binds: rare, the arm's accelerations are small against its torque limits)
ProxSuite's dense solver solves the full 7-variable QP, warm-started from its
previous solution. Set ``box_first=False`` to hand every step to ProxSuite
(the comparison in ``carefulness bench controller``).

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

import mujoco
import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from carefulness.errors import RobotModelError
from carefulness.robot.dynamics import ArmDynamics
from carefulness.robot.model import TIMESTEP
from carefulness.robot.modes import CAREFUL, ModeParams
from carefulness.robot.qp.limits import AccelerationBounds, TorqueBox
from carefulness.robot.qp.tasks import Objective, TaskTarget

__all__ = ["BOX_QP", "UNCONSTRAINED", "ControlOutput", "QPController", "TaskTarget"]

_SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
_SOLVED_NAME = _SOLVED.name
#: The status of a step whose box-constrained relaxation had no active bound and met the torque limits.
UNCONSTRAINED = "unconstrained"
#: The status of a step whose box-constrained relaxation (acceleration bounds active) met the torque limits.
BOX_QP = "box_qp"
# Looked up once (the control step runs every few milliseconds of simulated time; module attribute lookups add up).
_perf = time.perf_counter
_isfinite = math.isfinite
_abs, _maximum, _minimum, _multiply, _subtract = np.abs, np.maximum, np.minimum, np.multiply, np.subtract
# MuJoCo's box-constrained QP (projected Newton): 7 variables in about a microsecond.
_box_qp = mujoco.mju_boxQP
#: Number of arm joints (and of the QP's variables).
_N = 7


@dataclass(slots=True)
class ControlOutput:
    """One control step: ``tau`` (7,) [N m] to apply, ``qdd`` (7,) [rad/s^2] planned,
    solver ``status`` (:data:`UNCONSTRAINED`, :data:`BOX_QP`, a proxsuite status name, or
    ``"invalid_input"``), ``fallback`` (True if the fallback law was used), QP time ``solve_time_us`` [us],
    ``iterations`` (ProxSuite's; 0 when it was not called), and ``terms_time_us`` [us] spent in Pinocchio."""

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
    box_first:
        Solve the box-constrained relaxation with ``mju_boxQP`` first and call
        ProxSuite only when it violates a torque bound (the same solution; see
        the module docstring).

    Speed: one Pinocchio pass per step (:meth:`ArmDynamics.compute`); the QP
    data live in preallocated arrays updated in place (the objective as one
    stacked factor, :class:`~carefulness.robot.qp.tasks.Objective`); the
    relaxation is one ``mju_boxQP`` call; the ProxSuite dense QP (7 variables, native box constraints, 7 two-sided
    inequalities) is created once and warm-started from its previous solution.
    """

    def __init__(
        self,
        dynamics: ArmDynamics,
        params: ModeParams = CAREFUL,
        *,
        dt: float = TIMESTEP,
        q_posture: np.ndarray | None = None,
        qd_max: np.ndarray | None = None,
        tau_max: np.ndarray | None = None,
        limit_margin: float = 0.05,
        fallback_damping: float = 5.0,
        horizon: float = 0.05,
        vel_horizon: float = 0.01,
        max_iter: int = 200,
        eps_abs: float = 1e-6,
        box_first: bool = True,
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
        self.box_first = bool(box_first)
        self.n_fallbacks = 0
        self.n_steps = 0
        #: Steps solved without ProxSuite (the box-constrained relaxation, with no bound or with acceleration
        #: bounds active, met the torque limits) and with it.
        self.n_unconstrained = 0
        self.n_box_qp = 0
        self.n_proxsuite = 0
        self._qp: proxqp.dense.QP | None = None
        self._x: np.ndarray | None = None  # the solver's live solution vector and info (cached per QP object)
        self._info = None
        self._qp_stale = False  # steps were solved without ProxSuite since its last solve
        n = _N
        self._M = np.zeros((n, n))  # M(q), written by Pinocchio each step
        self._H = np.zeros((n, n))
        self._g = np.zeros(n)
        self._c = np.zeros(n)  # c = h + D qd: tau = M qdd + c
        self._damping = np.asarray(dynamics.damping, float).copy()
        # The box QP's solution qdd (also its next warm start) and its torques, the bounds on qdd, and the
        # torques' slack tau_max - |tau|.
        self._z_qdd, self._z_tau = np.zeros(n), np.zeros(n)
        self._lb_qdd, self._ub_qdd = np.zeros(n), np.zeros(n)
        self._slack = np.zeros(n)
        self._box_R = np.zeros((n, n + 7))  # mju_boxQP's workspace (its subspace Cholesky factor)
        self._torque_box = TorqueBox(self.tau_max)
        self._tau_lo, self._tau_hi = self._torque_box.lower, self._torque_box.upper
        self._l_tau = np.zeros(n)  # -tau_max - c
        self._u_tau = np.zeros(n)  # tau_max - c
        self._accel_bounds = AccelerationBounds(
            self.q_min, self.q_max, self.qd_max, horizon=horizon, vel_horizon=vel_horizon
        ).update
        self._obj = obj = Objective()
        # The objective's arrays and the tasks' updates, looked up once for the loop.
        self._ee_update, self._ee_vel = obj.ee.update, obj.ee.velocity_out
        self._tau_update = obj.torque.update
        self._y, self._yq, self._yqd, self._yw = obj.y, obj.q, obj.qd, obj.w
        self._F, self._Ft, self._Lt = obj.F, obj.Ft, obj.Lt
        self._ones_x = np.ones(n)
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
        qp = proxqp.dense.QP(_N, 0, _N, True)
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
        self._z_qdd.fill(0.0)  # no warm start of the box QP from a failed step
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
        M, c = self._M, self._c
        # Pinocchio is NaN-safe (no exception, NaN out), so one finiteness test of y below covers (q, qd)
        # and the target. J qd goes straight into the task's inputs.
        dyn.compute(yq, yqd, M_out=M, vel_out=self._ee_vel)
        t1 = _perf()
        t_terms = (t1 - t0) * 1e6
        self._ee_update(dyn, target)
        _multiply(self._damping, yqd, out=c)  # c = h + D qd
        c += dyn.h
        self._tau_update(M, c)
        y = self._y
        if not _isfinite(y.dot(self._ones_y)):  # y = [s_ee, s_tau, q, qd, 1]
            q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
            return self._fallback(q, qd, "invalid_input", 0.0, 0, t_terms if _isfinite(q.sum() + qd.sum())
                                  else 0.0)
        # Objective: H = F^T F, g = L^T y (see carefulness.robot.qp.tasks.Objective); bounds on qdd.
        H, g, Ft, F = self._H, self._g, self._Ft, self._F
        Ft.dot(F, out=H)
        self._Lt.dot(y, out=g)
        open_box = self._accel_bounds(self._yw, self._lb_qdd, self._ub_qdd)
        z_qdd, z_tau = self._z_qdd, self._z_tau
        if self.box_first and open_box:  # a joint beyond a limit collapses its interval: ProxSuite takes it
            # The QP without its torque inequality (warm-started from the last step's qdd; reads H's lower
            # triangle) ...
            n_free = _box_qp(z_qdd, self._box_R, None, H, g, self._lb_qdd, self._ub_qdd)
            if n_free >= 0:
                M.dot(z_qdd, out=z_tau)
                z_tau += c
                # ... is the QP's solution when its torques are within the (symmetric) limits: mju_boxQP's
                # qdd is inside its box by construction. NaN fails the test.
                sl = self._slack
                _subtract(self._tau_hi, _abs(z_tau, out=sl), out=sl)
                if sl[sl.argmin()] >= 0.0:
                    self._qp_stale = True
                    if n_free == _N:
                        self.n_unconstrained += 1
                        status = UNCONSTRAINED
                    else:
                        self.n_box_qp += 1
                        status = BOX_QP
                    return ControlOutput(z_tau.copy(), z_qdd.copy(), status, False, (_perf() - t1) * 1e6, 0,
                                         t_terms)
        self.n_proxsuite += 1
        if self._qp_stale:
            # ProxSuite last ran steps ago: its warm start and preconditioner belong to another problem.
            self._qp = None
        self._qp_stale = False
        l_tau, u_tau = self._l_tau, self._u_tau
        _subtract(self._tau_lo, c, out=l_tau)
        _subtract(self._tau_hi, c, out=u_tau)
        try:
            if self._qp is None:
                qp = self._new_qp()
                qp.init(H, g, None, None, M, l_tau, u_tau, self._lb_qdd, self._ub_qdd)
                self._qp = qp
                res = qp.results
                self._x, self._info = res.x, res.info  # live views, valid as long as qp
            else:
                qp = self._qp
                qp.update(H, g, None, None, M, l_tau, u_tau, self._lb_qdd, self._ub_qdd,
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
        z_qdd[:] = x  # the next box QP starts from here
        tau = M.dot(x)
        tau += c
        _maximum(tau, self._tau_lo, out=tau)  # the torque box (TorqueBox.clip, inline): ProxSuite's tolerance
        _minimum(tau, self._tau_hi, out=tau)
        return ControlOutput(tau, x.copy(), _SOLVED_NAME, False, t_solve, int(info.iter), t_terms)
