"""Torque control of the arm as one dense QP per step (paper Eq. 4 to 7), solved by ProxSuite.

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

Solving: the objective's minimiser without constraints is one Cholesky solve
(MuJoCo's ``mju_cholFactor`` / ``mju_cholSolve``, already loaded for the
physics); when it satisfies every bound it *is* the QP's solution
(the QP is convex: the unconstrained minimiser, if feasible, is optimal, with
all multipliers zero), and the step reports ``status == "unconstrained"`` and
0 iterations. Otherwise ProxSuite's dense solver solves the 7-variable QP,
warm-started from its previous solution. Bounds stay active (or inactive)
for hundreds of steps in a row (in the pick and place the arm works at its
joint speed limits), so each step starts from the last one's active set, as
ProxSuite's multipliers gave it: none -> the unconstrained minimiser is
tried; only acceleration bounds -> those variables are fixed on their bounds,
the others come from one Cholesky solve, and the KKT conditions are checked
(every bound holds, every fixed bound's multiplier has its sign): if they
hold it is the QP's exact solution (``status == "active_set"``); if not, one
primal-dual active-set correction (wrong-signed bounds leave the set, violated
ones join it) is solved and checked the same way; if that fails too, or a
torque bound was active, ProxSuite solves the step and sets the next active set. Set ``unconstrained_first=False`` to hand every step to ProxSuite.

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
from carefulness.robot.modes import CAREFUL, ModeParams
from carefulness.robot.qp.limits import AccelerationBounds, TorqueBox
from carefulness.robot.qp.tasks import Objective, TaskTarget

__all__ = ["ACTIVE_SET", "UNCONSTRAINED", "ControlOutput", "QPController", "TaskTarget"]

_SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
_SOLVED_NAME = _SOLVED.name
#: The status of a step whose unconstrained minimiser satisfied every bound (no ProxSuite call).
UNCONSTRAINED = "unconstrained"
#: The status of a step solved with the previous step's active acceleration bounds, KKT verified.
ACTIVE_SET = "active_set"
#: ProxSuite multipliers beyond this mark a bound active.
_ACTIVE_TOL = 1e-9
#: Solves with a warm-started active set (the first, then corrections) before a step goes to ProxSuite.
_ACTIVE_SET_ROUNDS = 2
# Looked up once (the control step runs at 1 kHz; module attribute lookups add up).
_perf = time.perf_counter
_isfinite = math.isfinite
_multiply, _maximum, _minimum, _subtract, _negative = np.multiply, np.maximum, np.minimum, np.subtract, np.negative
# MuJoCo's dense Cholesky (in place) and its solve: a 7 x 7 factorisation costs less than the call into it.
_chol_factor, _chol_solve = mujoco.mju_cholFactor, mujoco.mju_cholSolve
#: Number of arm joints (and of the QP's variables).
_N = 7


@dataclass(slots=True)
class ControlOutput:
    """One control step: ``tau`` (7,) [N m] to apply, ``qdd`` (7,) [rad/s^2] planned,
    solver ``status`` (:data:`UNCONSTRAINED`, a proxsuite status name, or ``"invalid_input"``),
    ``fallback`` (True if the fallback law was used), QP time ``solve_time_us`` [us],
    ``iterations`` (ProxSuite's; 0 when unconstrained), and ``terms_time_us`` [us] spent in Pinocchio."""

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
    unconstrained_first:
        Try the unconstrained minimiser first and call ProxSuite only when it
        violates a bound (the same solution; see the module docstring).

    Speed: one Pinocchio pass per step (:meth:`ArmDynamics.compute`); the QP
    data live in preallocated arrays updated in place (the objective as one
    stacked factor, :class:`~carefulness.robot.qp.tasks.Objective`); the
    ProxSuite dense QP (7 variables, native box constraints, 7 two-sided
    inequalities) is created once and warm-started from its previous solution.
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
        unconstrained_first: bool = True,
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
        self.unconstrained_first = bool(unconstrained_first)
        self.n_fallbacks = 0
        self.n_steps = 0
        #: Steps solved without ProxSuite (the unconstrained minimiser, or the last step's active set, was the
        #: solution) and with it.
        self.n_unconstrained = 0
        self.n_active_set = 0
        self.n_proxsuite = 0
        self._qp: proxqp.dense.QP | None = None
        self._x: np.ndarray | None = None  # the solver's live solution vector and info (cached per QP object)
        self._info = None
        self._z_mult: np.ndarray | None = None  # its multipliers of the inequalities and the box
        self._try_unconstrained = self.unconstrained_first
        self._active: tuple[np.ndarray, ...] | None = None  # the active set to try first (see _solve_fixed)
        self._qp_stale = False  # steps were solved without ProxSuite since its last solve
        self._active_sets: dict[tuple[bytes, bytes], tuple[np.ndarray, ...]] = {}
        n = _N
        self._M = np.zeros((n, n))  # M(q), written by Pinocchio each step
        self._H = np.zeros((n, n))
        self._g = np.zeros(n)
        self._c = np.zeros(n)  # c = h + D qd: tau = M qdd + c
        self._damping = np.asarray(dynamics.damping, float).copy()
        # z = [qdd, tau] of the candidate solution, and its bounds [lb_qdd, -tau_max], [ub_qdd, tau_max].
        self._z = np.zeros(2 * n)
        self._z_qdd, self._z_tau = self._z[:n], self._z[n:]
        self._lb = np.zeros(2 * n)
        self._ub = np.zeros(2 * n)
        self._lb_qdd, self._ub_qdd = self._lb[:n], self._ub[:n]
        self._b_fixed, self._t7, self._H_fixed = np.zeros(n), np.zeros(n), np.zeros((n, n))
        self._slack = np.zeros(4 * n)
        self._slack_lo, self._slack_hi = self._slack[:2 * n], self._slack[2 * n:]
        self._torque_box = TorqueBox(self.tau_max)
        self._lb[n:], self._ub[n:] = self._torque_box.lower, self._torque_box.upper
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
        self._try_unconstrained = self.unconstrained_first
        self._active = None
        self._qp = None  # the next step starts the QP afresh (no warm start from a failed solve)
        return ControlOutput(self.fallback_torque(q, qd), np.zeros(_N), status, True, t_solve, iters, t_terms)

    # -- warm-started active set ----------------------------------------------------------------------
    def _remember_active_set(self, z_mult: np.ndarray) -> None:
        """From ProxSuite's multipliers (7 torque inequalities, then the 7 box bounds; positive on an upper
        bound): no active constraint -> try the unconstrained minimiser next; only acceleration bounds
        active -> try them as the next step's active set; a torque bound active -> ProxSuite again."""
        torque, box = z_mult[:_N], z_mult[_N:]
        self._active = None
        self._try_unconstrained = False
        if torque.dot(torque) > 0.0:
            return
        upper, lower = box > _ACTIVE_TOL, box < -_ACTIVE_TOL
        if not upper.any() and not lower.any():
            self._try_unconstrained = True
            return
        self._active = self._prepared(upper, lower)

    def _prepared(self, upper: np.ndarray, lower: np.ndarray) -> tuple[np.ndarray, ...]:
        """The masks :meth:`_solve_fixed` uses for the active set (upper, lower), built once per set."""
        key = (upper.tobytes(), lower.tobytes())
        prepared = self._active_sets.get(key)
        if prepared is None:
            fixed = upper | lower
            free = (~fixed).astype(float)
            prepared = (upper.copy(), lower.copy(), np.outer(free, free), np.diag(fixed.astype(float)), free,
                        upper.astype(float) - lower.astype(float))
            self._active_sets[key] = prepared
        return prepared

    def _solve_fixed(self, active: tuple[np.ndarray, ...], c: np.ndarray) -> bool:
        """The QP's solution with the acceleration bounds of ``active`` as the active set, if it is one.

        The fixed variables sit on their bounds ``b``; the free ones solve ``H_FF qdd_F = -(g + H b)_F``,
        written as one 7 x 7 system with the fixed rows and columns replaced by the identity. It is the
        QP's optimum when every bound holds and every fixed bound's multiplier has its sign
        (``(H qdd + g)_j <= 0`` on an upper bound, ``>= 0`` on a lower one): the KKT conditions. Writes
        ``z = [qdd, tau]``; leaves ``H`` and ``g`` as they are.
        """
        H, g, z, z_qdd, z_tau = self._H, self._g, self._z, self._z_qdd, self._z_tau
        b, t, Hm = self._b_fixed, self._t7, self._H_fixed
        sl = self._slack
        for round_ in range(_ACTIVE_SET_ROUNDS):
            upper, lower, ff, dfix, free, sign = active
            b.fill(0.0)
            np.copyto(b, self._ub_qdd, where=upper)  # b is zero on the free variables
            np.copyto(b, self._lb_qdd, where=lower)
            _multiply(H, ff, out=Hm)
            Hm += dfix
            H.dot(b, out=t)
            t += g
            t *= free
            _subtract(b, t, out=t)  # right-hand side: b on the fixed rows, -(g + H b) on the free ones
            if _chol_factor(Hm, 0.0) != _N:
                return False
            _chol_solve(z_qdd, Hm, t)
            self._M.dot(z_qdd, out=z_tau)
            z_tau += c
            _subtract(z, self._lb, out=self._slack_lo)
            _subtract(self._ub, z, out=self._slack_hi)
            H.dot(z_qdd, out=t)
            t += g
            t *= sign  # positive where a fixed bound's multiplier has the wrong sign
            primal_ok = sl[sl.argmin()] >= 0.0  # (NaN fails)
            if primal_ok and t[t.argmax()] <= 0.0:
                if round_:
                    self._active = active  # the next step starts from the corrected set
                return True
            if round_ + 1 == _ACTIVE_SET_ROUNDS or sl[_N:2 * _N].min() < 0.0 or sl[3 * _N:].min() < 0.0:
                return False  # out of rounds, or a torque bound (left to ProxSuite) violated
            # One primal-dual active-set round: drop the wrong-signed bounds, add the violated ones.
            wrong = t > 0.0
            new_upper = (upper & ~wrong) | (sl[2 * _N:3 * _N] < 0.0)
            new_lower = (lower & ~wrong) | (sl[:_N] < 0.0)
            if not new_upper.any() and not new_lower.any():
                return False
            active = self._prepared(new_upper, new_lower)
        return False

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
        self._accel_bounds(self._yw, self._lb_qdd, self._ub_qdd)
        z, z_qdd, z_tau = self._z, self._z_qdd, self._z_tau
        if self._active is not None:
            # Last step's active acceleration bounds, fixed; the exact solution if the KKT conditions hold.
            if self._solve_fixed(self._active, c):
                self.n_active_set += 1
                self._qp_stale = True
                return ControlOutput(z_tau.copy(), z_qdd.copy(), ACTIVE_SET, False, (_perf() - t1) * 1e6, 0,
                                     t_terms)
        elif self._try_unconstrained:
            # The unconstrained minimiser H qdd = -g (Cholesky, in place: H is overwritten) ...
            if _chol_factor(H, 0.0) == _N:  # full rank: H is positive definite
                _chol_solve(z_qdd, H, g)
                _negative(z_qdd, out=z_qdd)
                M.dot(z_qdd, out=z_tau)
                z_tau += c
                # ... is the QP's solution when it satisfies every bound (NaN fails the test).
                _subtract(z, self._lb, out=self._slack_lo)
                _subtract(self._ub, z, out=self._slack_hi)
                sl = self._slack
                if sl[sl.argmin()] >= 0.0:
                    self.n_unconstrained += 1
                    self._qp_stale = True
                    return ControlOutput(z_tau.copy(), z_qdd.copy(), UNCONSTRAINED, False, (_perf() - t1) * 1e6, 0,
                                         t_terms)
            Ft.dot(F, out=H)  # ProxSuite needs H (the Cholesky solve overwrote it)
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
                self._x, self._info, self._z_mult = res.x, res.info, res.z  # live views, valid as long as qp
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
        # Bounds stay active (or inactive) for many steps in a row: the next step starts from this one's.
        if self.unconstrained_first:
            self._remember_active_set(self._z_mult)
        tau = M.dot(x)
        tau += c
        _maximum(tau, self._tau_lo, out=tau)  # the torque box (TorqueBox.clip, inline): ProxSuite's tolerance
        _minimum(tau, self._tau_hi, out=tau)
        return ControlOutput(tau, x.copy(), _SOLVED_NAME, False, t_solve, int(info.iter), t_terms)
