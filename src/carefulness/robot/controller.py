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

import math
import time
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from proxsuite import proxqp

from carefulness.robot.dynamics import ArmDynamics, DynTerms
from carefulness.robot.modes import CAREFUL, ModeParams

__all__ = [
    "ControlOutput",
    "QPController",
    "TaskTarget",
    "acceleration_bounds",
]

_SOLVED = proxqp.QPSolverOutput.PROXQP_SOLVED
_SOLVED_NAME = _SOLVED.name


_ZERO3 = np.zeros(3)
_ZERO3.flags.writeable = False


def _copy_reference(buf: np.ndarray, v: np.ndarray, nonzero: list[bool], i: int) -> None:
    """Copy a reference term into its slot of the task map, skipping the copy while it stays the shared zero.

    ``nonzero[i]`` remembers whether the slot holds anything but zeros.
    """
    if nonzero[i] or v is not _ZERO3:
        buf[:] = v
        nonzero[i] = v is not _ZERO3


def _zero3() -> np.ndarray:
    return _ZERO3


@dataclass(frozen=True)
class TaskTarget:
    """Desired tool-frame motion, world frame: position [m], velocity [m/s], acceleration [m/s^2];
    orientation (3, 3) with angular velocity [rad/s] and acceleration [rad/s^2] (None: no orientation task)."""

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=_zero3)  # defaults: one shared read-only zero vector
    acc: np.ndarray = field(default_factory=_zero3)
    rot: np.ndarray | None = None
    ang_vel: np.ndarray = field(default_factory=_zero3)
    ang_acc: np.ndarray = field(default_factory=_zero3)
    #: Hold ``rot`` even in a mode that leaves the orientation free (e.g. while grasping).
    orientation_required: bool = False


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
        # QP data, preallocated and updated in place; only the changing blocks are written per step.
        self._A = np.zeros((7, 14))
        self._A[:, 7:] = -np.eye(7)  # constant: the -tau part of [M, -I]
        self._AM = self._A[:, :7]  # M goes here
        self._H = np.zeros((14, 14))  # tau block (torque regularisation) set by the params setter
        self._H7 = self._H[:7, :7]
        self._g = np.zeros(14)  # the tau part stays zero
        self._g7 = self._g[:7]
        self._b = np.zeros(7)
        self._lb = np.zeros(14)
        self._ub = np.zeros(14)
        self._lb[7:], self._ub[7:] = -self.tau_max, self.tau_max
        self._lb7, self._ub7 = self._lb[:7], self._ub[:7]
        self._neg_tau_max = -self.tau_max
        self._neg_damping = -np.asarray(dynamics.damping, float)
        # State vector y = [sqrt(2 W) r (6), q (7), qd (7), 1], r = Jdot qd - xdd the task residual.
        self._y = np.zeros(21)
        self._y[20] = 1.0
        self._r = self._y[:6]
        self._yq, self._yqd = self._y[6:13], self._y[13:20]
        self._yw = self._y[6:21]  # [q, qd, 1]
        self._ones14 = np.ones(14)
        self._ones21 = np.ones(21)
        self._RRt = np.zeros((3, 3))
        self._H7buf = np.zeros((7, 7))
        # Target slots of u (vel, acc, ang_vel, ang_acc) that may hold non-zero values; a target field that is
        # the shared zero default is not copied into a slot already zero.
        self._u_nz = [True, True, True, True]
        # Task inputs u = [x_d - x, xd_d, xdd_d (position, 3 each), log3(R_d R^T), w_d, wd_d (3 each), vel (6),
        # Jdot qd (6)]; r = R u with R per mode (see the params setter).
        self._u = np.zeros(30)
        self._u_epos, self._u_vel, self._u_acc = self._u[0:3], self._u[3:6], self._u[6:9]
        self._u_erot, self._u_angvel, self._u_angacc = self._u[9:12], self._u[12:15], self._u[15:18]
        self._u_rot = self._u[9:18]
        self._u_v, self._u_jdqd = self._u[18:24], self._u[24:30]
        # Objective factor G (28, 7), rows [sqrt(2 w_post) I (7); sqrt(2 W) J (6); 2 w_post kp_post I (7);
        # 2 w_post kd_post I (7); c], c = -2 w_post kp_post q_post: H_qdd = G[:13]^T G[:13] and
        # g_qdd = G[7:]^T y with y = [sqrt(2 W) r, q, qd, 1]. Only the J rows change per step.
        self._G = np.zeros((28, 7))
        self._G_J = self._G[7:13]
        self._GH, self._GHt, self._Ggt = self._G[:13], self._G[:13].T, self._G[7:].T
        # Acceleration bounds (see acceleration_bounds) as one linear map of [q, qd, 1]: rows position lower,
        # position upper, velocity lower, velocity upper.
        k, tv = 2.0 / (horizon * horizon), 1.0 / vel_horizon
        K = np.zeros((28, 15))
        eye = np.eye(7)
        for i, (lim, pos) in enumerate(((self.q_min, True), (self.q_max, True), (-self.qd_max, False),
                                        (self.qd_max, False))):
            rows = K[7 * i:7 * i + 7]
            if pos:
                rows[:, :7] = -k * eye
                rows[:, 7:14] = -k * horizon * eye
                rows[:, 14] = k * lim
            else:
                rows[:, 7:14] = -tv * eye
                rows[:, 14] = tv * lim
        # Two more blocks for the crossing test: position upper - velocity lower, velocity upper - position lower
        # (the other two pairs cannot cross).
        self._K = np.vstack([K, K[7:14] - K[14:21], K[21:28] - K[0:7]])
        self._S = np.zeros(42)
        self._S_plo, self._S_phi, self._S_vlo, self._S_vhi = (self._S[7 * i:7 * i + 7] for i in range(4))
        self._S_gap = self._S[28:]
        self._x = None  # the solver's live solution vector and info (cached per QP object)
        self._info = None
        self._q_posture = np.zeros(7)
        self.set_posture(np.zeros(7) if q_posture is None else q_posture)
        self.params = params

    # -- configuration ------------------------------------------------------------------------------
    @property
    def params(self) -> ModeParams:
        """The handling mode; setting it recomputes the per-mode constants."""
        return self._params

    @params.setter
    def params(self, params: ModeParams) -> None:
        self._params = params
        p = params
        kp6 = {True: np.array([p.kp_pos] * 3 + [p.kp_rot] * 3), False: np.array([p.kp_pos] * 3 + [0.0] * 3)}
        kd6 = {True: np.array([p.kd("pos")] * 3 + [p.kd("rot")] * 3),
               False: np.array([p.kd("pos")] * 3 + [p.kd_rot_free] * 3)}
        # sqrt(2 W): objective 2 J^T W J = (sqrt(2 W) J)^T (sqrt(2 W) J), gradient 2 J^T W r.
        sw2 = {True: np.sqrt(2.0 * np.array([p.w_pos] * 3 + [p.w_rot] * 3)),
               False: np.sqrt(2.0 * np.array([p.w_pos] * 3 + [p.w_rot_free] * 3))}
        # sqrt(2 W) r, r = Jdot qd - xdd = Jdot qd - Kp e - Kd (v_d - v) - a_d, as R u (see __init__ for u).
        self._mats = {}
        for hold in (True, False):
            R = np.zeros((6, 30))
            for j in range(3):
                R[j, j], R[j, 3 + j], R[j, 6 + j] = -kp6[hold][j], -kd6[hold][j], -1.0
                if hold:
                    R[3 + j, 9 + j], R[3 + j, 12 + j], R[3 + j, 15 + j] = -kp6[hold][3 + j], -kd6[hold][3 + j], -1.0
            R[np.arange(6), 18 + np.arange(6)] = kd6[hold]
            R[np.arange(6), 24 + np.arange(6)] = 1.0
            w = sw2[hold]
            # a scalar weight when uniform (a cheaper multiply per step)
            self._mats[hold] = (w[:, None] * R, float(w[0]) if np.all(w == w[0]) else w[:, None].copy())
        self._H[7:, 7:] = 2.0 * p.w_tau * np.eye(7)
        self._c_kp_post = 2.0 * p.w_posture * p.kp_posture
        self._c_kd_post = 2.0 * p.w_posture * p.kd("posture")
        G, eye = self._G, np.eye(7)
        G[:7] = np.sqrt(2.0 * p.w_posture) * eye
        G[13:20] = self._c_kp_post * eye
        G[20:27] = self._c_kd_post * eye
        G[27] = -self._c_kp_post * self._q_posture

    def set_mode(self, params: ModeParams) -> None:
        """Switch handling mode (gains, weights, orientation task)."""
        self.params = params

    def set_posture(self, q_posture: np.ndarray) -> None:
        """Set the posture [rad] of the null-space term (finite, 7 values)."""
        qp = np.array(q_posture, dtype=float).reshape(7)
        if not np.all(np.isfinite(qp)):
            raise ValueError("the posture must be 7 finite joint angles [rad]")
        self._q_posture = qp
        if hasattr(self, "_params"):
            self._G[27] = -self._c_kp_post * qp

    @property
    def q_posture(self) -> np.ndarray:
        """Posture [rad] of the null-space term (set it with :meth:`set_posture` or by assignment)."""
        return self._q_posture

    @q_posture.setter
    def q_posture(self, q_posture: np.ndarray) -> None:
        self.set_posture(q_posture)

    def _new_qp(self) -> proxqp.dense.QP:
        qp = proxqp.dense.QP(14, 7, 0, True)
        # On proxsuite 0.8 the warm-start option must be set before init.
        qp.settings.initial_guess = proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
        qp.settings.eps_abs = self.eps_abs
        qp.settings.eps_rel = 0.0
        qp.settings.max_iter = self.max_iter
        qp.settings.verbose = False
        qp.settings.compute_timings = False
        qp.settings.check_duality_gap = False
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

    def _bounds(self, q: np.ndarray, qd: np.ndarray) -> None:
        """:func:`acceleration_bounds` into ``_lb[:7]``, ``_ub[:7]`` (fast path, same result up to rounding).

        Uses ``q``, ``qd`` from the state vector ``_y`` (written by :meth:`step`); ``q``, ``qd`` are only
        used by the reference implementation when the bounds cross."""
        lb, ub = self._lb7, self._ub7
        self._K.dot(self._yw, out=self._S)  # position lower, upper; velocity lower, upper; gaps
        np.maximum(self._S_plo, self._S_vlo, out=lb)
        np.minimum(self._S_phi, self._S_vhi, out=ub)
        gap = self._S_gap
        if gap[gap.argmin()] < 1e-6:  # rare: (nearly) crossed, a joint beyond a limit; use the reference
            lo, hi = acceleration_bounds(
                q, qd, self.q_min, self.q_max, self.qd_max, horizon=self.horizon, vel_horizon=self.vel_horizon
            )
            lb[:], ub[:] = lo, hi

    def step(self, q: np.ndarray, qd: np.ndarray, target: TaskTarget) -> ControlOutput:
        """Solve one control step at state ``(q, qd)`` for ``target``; never raises on bad numbers."""
        self.n_steps += 1
        t0 = time.perf_counter()
        yq, yqd = self._yq, self._yqd
        yq[:] = q  # the state vector y holds (q, qd): every linear map below reads it
        yqd[:] = qd
        dyn = self.dyn
        # Pinocchio is NaN-safe (no exception, NaN out), so one finiteness test of y below covers (q, qd)
        # and the target. M goes straight into the equality matrix, J qd into u.
        dyn.compute(yq, yqd, M_out=self._AM, vel_out=self._u_v)
        t1 = time.perf_counter()
        t_terms = (t1 - t0) * 1e6
        p = self._params
        hold = target.rot is not None and (p.hold_orientation or target.orientation_required)
        # Task residual r = Jdot qd - xdd, xdd = Kp e + Kd ed + xdd_d (paper Eq. 7), as one map of u.
        np.subtract(target.pos, dyn.pos, out=self._u_epos)
        nz = self._u_nz
        _copy_reference(self._u_vel, target.vel, nz, 0)
        _copy_reference(self._u_acc, target.acc, nz, 1)
        if hold:
            self._u_erot[:] = pin.log3(np.dot(target.rot, dyn.rot.T, out=self._RRt))
            _copy_reference(self._u_angvel, target.ang_vel, nz, 2)
            _copy_reference(self._u_angacc, target.ang_acc, nz, 3)
        else:  # orientation free: only damp the angular velocity (gain kd_rot_free, in R)
            self._u_rot.fill(0.0)
            nz[2] = nz[3] = False
        self._u_jdqd[:] = dyn.Jdqd
        R, sw2 = self._mats[hold]
        R.dot(self._u, out=self._r)  # sqrt(2 W) r
        if not math.isfinite(self._y.dot(self._ones21)):  # y = [sqrt(2 W) r, q, qd, 1]
            q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
            return self._fallback(q, qd, "invalid_input", 0.0, 0, t_terms if math.isfinite(q.sum() + qd.sum())
                                  else 0.0)
        # Objective: H = 2 J^T W J + 2 w_post I (+ 2 w_tau I on tau), g = 2 J^T W r + 2 w_post (Kp_post (q -
        # q_post) + Kd_post qd) (zero on tau); see __init__ for G.
        np.multiply(dyn.J, sw2, out=self._G_J)
        self._GHt.dot(self._GH, out=self._H7buf)
        self._H7[...] = self._H7buf
        self._Ggt.dot(self._y, out=self._g7)
        # Equality: M qdd - tau = -(h + D qd).
        b = self._b
        np.multiply(self._neg_damping, yqd, out=b)
        b -= dyn.h
        self._bounds(yq, yqd)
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
            return self._fallback(yq.copy(), yqd.copy(), f"error: {exc}", (time.perf_counter() - t1) * 1e6, 0,
                                  t_terms)
        t_solve = (time.perf_counter() - t1) * 1e6
        info = self._info
        status = info.status
        x = self._x
        if status != _SOLVED or not math.isfinite(x.dot(self._ones14)):
            return self._fallback(yq.copy(), yqd.copy(), status.name, t_solve, int(info.iter), t_terms)
        tau = np.maximum(x[7:], self._neg_tau_max)
        np.minimum(tau, self.tau_max, out=tau)
        return ControlOutput(tau, x[:7].copy(), _SOLVED_NAME, False, t_solve, int(info.iter), t_terms)
