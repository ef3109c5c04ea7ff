"""The QP objective's terms over the joint accelerations ``qdd`` (7,) [rad/s^2], and how they are stacked.

World frame; positions [m], orientations as rotation matrices, accelerations
[m/s^2] and [rad/s^2]. The QP's variables are ``qdd``; the torques follow
from the equations of motion, ``tau = M qdd + h + D qd``. The objective is
``0.5 qdd^T H qdd + g^T qdd`` with

- **end-effector task** (:class:`EndEffectorTask`, paper Eq. 7):
  ``|sqrt(W) (J qdd + Jdot qd - xdd*)|^2``, the task acceleration
  ``xdd* = Kp (x_d - x) + Kd (xd_d - xd) + xdd_d``: position rows, and
  orientation rows with the error ``log3(R_d R^T)`` [rad] when the
  orientation is held (else they only damp the tool's angular velocity,
  ``wdd* = -kd_rot_free w``, with weight ``w_rot_free``);
- **posture task** (:class:`PostureTask`): ``w_post |qdd - qdd_post|^2``,
  ``qdd_post = Kp_post (q_post - q) - Kd_post qd``, which settles the
  redundant degree of freedom;
- **torque regularisation** (:class:`TorqueTask`): ``w_tau |tau|^2`` with
  ``tau = M qdd + h + D qd`` (:func:`torque_hessian` is its Hessian over ``tau``,
  the reference form with the torques as variables).

Gains and weights come from a :class:`~carefulness.robot.modes.ModeParams`.

The stacking (:class:`Objective`): each term gives a Hessian factor ``F``
(``H = sum F^T F``) and a gradient map ``L`` applied to a vector ``s``
(``g = sum L^T s``). The end-effector task's factor is also its gradient
map (``F_ee = L_ee = sqrt(2 W) J``, ``s_ee = sqrt(2 W) (Jdot qd - xdd*)``), and
so is the torque term's once the torques are eliminated through the equations
of motion (``tau = M qdd + c``, ``c = h + D qd``: ``F_tau = L_tau = sqrt(2 w_tau) M``,
``s_tau = sqrt(2 w_tau) c``); the posture task's gradient is linear in the
state ``w = [q, qd, 1]``. So one matrix
``G = [F_post (7); F_ee (6); F_tau (7); L_post (15)]`` (35, 7) and one vector
``y = [s_ee (6); s_tau (7); w (15)]`` (28,) give ``H = G[:20]^T G[:20]`` and
``g = G[7:]^T y``: two BLAS calls per control step, and only ``F_ee``,
``F_tau`` and ``s`` change from step to step. No I/O.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from carefulness.robot.dynamics import ArmDynamics, DynTerms
from carefulness.robot.modes import ModeParams

__all__ = [
    "ZERO3",
    "EndEffectorTask",
    "Objective",
    "PostureTask",
    "TaskTarget",
    "TorqueTask",
    "task_acceleration",
    "torque_hessian",
]

# Looked up once (the end-effector task is updated at every control step).
_subtract, _multiply, _dot, _log3 = np.subtract, np.multiply, np.dot, pin.log3

#: The shared read-only zero vector: a target field that *is* this object is known to be zero, so the
#: end-effector task need not copy it into a slot that is zero already.
ZERO3 = np.zeros(3)
ZERO3.flags.writeable = False


def _zero3() -> np.ndarray:
    return ZERO3


@dataclass(slots=True)
class TaskTarget:
    """Desired tool-frame motion, world frame: position [m], velocity [m/s], acceleration [m/s^2];
    orientation (3, 3) with angular velocity [rad/s] and acceleration [rad/s^2] (None: no orientation task).

    The controller only reads it, within :meth:`QPController.step`; a control loop may keep one target and
    assign its fields at every step (cheaper than a new object per step). The arrays are not
    copied: assign new arrays (or rows of precomputed ones) rather than writing into them in place.
    """

    pos: np.ndarray
    vel: np.ndarray = field(default_factory=_zero3)  # defaults: the shared read-only zero vector
    acc: np.ndarray = field(default_factory=_zero3)
    rot: np.ndarray | None = None
    ang_vel: np.ndarray = field(default_factory=_zero3)
    ang_acc: np.ndarray = field(default_factory=_zero3)
    #: Hold ``rot`` even in a mode that leaves the orientation free (e.g. while grasping).
    orientation_required: bool = False


def task_acceleration(params: ModeParams, terms: DynTerms, target: TaskTarget, with_rotation: bool) -> np.ndarray:
    """``xdd*`` (6,) of paper Eq. 7, position rows then orientation rows (world frame): the reference formula.

    The orientation rows are zero unless ``with_rotation`` and the target has
    an orientation. :class:`EndEffectorTask` computes the same in the loop.
    """
    p = params
    xdd = np.zeros(6)
    xdd[:3] = p.kp_pos * (target.pos - terms.pos) + p.kd("pos") * (target.vel - terms.vel[:3]) + target.acc
    if with_rotation and target.rot is not None:
        e_rot = pin.log3(target.rot @ terms.rot.T)
        xdd[3:] = p.kp_rot * e_rot + p.kd("rot") * (target.ang_vel - terms.vel[3:]) + target.ang_acc
    return xdd


def torque_hessian(params: ModeParams) -> np.ndarray:
    """The torque regularisation's Hessian over ``tau`` (7, 7): ``2 w_tau I`` (reference form, torques as
    variables; the controller eliminates them, :class:`TorqueTask`)."""
    return 2.0 * params.w_tau * np.eye(7)


def _blocks(layout: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    """Consecutive slices of named blocks, in order."""
    out, start = {}, 0
    for name, size in layout:
        out[name] = slice(start, start + size)
        start += size
    return out


#: Inputs ``u`` of the end-effector task's residual map, in order: the position error ``x_d - x`` [m],
#: the reference velocity and acceleration, the orientation error ``log3(R_d R^T)`` [rad], the reference
#: angular velocity and acceleration, the tool's velocity ``J qd`` (6) and ``Jdot qd`` (6).
EE_INPUTS = _blocks((("e_pos", 3), ("vel_d", 3), ("acc_d", 3), ("e_rot", 3), ("ang_vel_d", 3), ("ang_acc_d", 3),
                     ("vel", 6), ("jdot_qd", 6)))
_N_INPUTS = EE_INPUTS["jdot_qd"].stop


class EndEffectorTask:
    """The tool's task (paper Eq. 7) as a residual ``s = sqrt(2 W) (Jdot qd - xdd*)`` and factor ``sqrt(2 W) J``.

    ``s = R u`` is one matrix-vector product of the inputs ``u`` (see
    :data:`EE_INPUTS`), with ``R`` (6, 30) per mode and per whether the
    orientation is held (built by :meth:`set_params`). :meth:`update` writes
    ``s`` into ``residual_out`` (6,) and ``sqrt(2 W) J`` into
    ``factor_out`` (6, 7), views of the :class:`Objective`'s arrays.
    """

    ROWS = 6

    def __init__(self, residual_out: np.ndarray, factor_out: np.ndarray) -> None:
        self._r = residual_out
        self._F = factor_out
        self._u = np.zeros(_N_INPUTS)
        u, b = self._u, EE_INPUTS
        self._u_epos, self._u_vel, self._u_acc = u[b["e_pos"]], u[b["vel_d"]], u[b["acc_d"]]
        self._u_erot, self._u_angvel, self._u_angacc = u[b["e_rot"]], u[b["ang_vel_d"]], u[b["ang_acc_d"]]
        self._u_rot = u[b["e_rot"].start:b["ang_acc_d"].stop]
        self._u_jdqd = u[b["jdot_qd"]]
        #: Where :meth:`ArmDynamics.compute` writes the tool velocity ``J qd`` (6,).
        self.velocity_out = u[b["vel"]]
        self._RRt = np.zeros((3, 3))
        # Reference slots (vel, acc, ang_vel, ang_acc) that may hold non-zero values; a target field that
        # is the shared zero default is not copied into a slot already zero.
        self._nz = [True, True, True, True]
        self._maps: dict[bool, tuple[np.ndarray, float | np.ndarray]] = {}
        self._hold_always = True

    def set_params(self, p: ModeParams) -> None:
        """Build the residual maps of mode ``p``: ``(sqrt(2 W) R, sqrt(2 W))`` with and without the orientation."""
        b = EE_INPUTS
        kp6 = {True: np.array([p.kp_pos] * 3 + [p.kp_rot] * 3), False: np.array([p.kp_pos] * 3 + [0.0] * 3)}
        kd6 = {True: np.array([p.kd("pos")] * 3 + [p.kd("rot")] * 3),
               False: np.array([p.kd("pos")] * 3 + [p.kd_rot_free] * 3)}
        # sqrt(2 W): objective 2 J^T W J = (sqrt(2 W) J)^T (sqrt(2 W) J), gradient 2 J^T W r.
        sw2 = {True: np.sqrt(2.0 * np.array([p.w_pos] * 3 + [p.w_rot] * 3)),
               False: np.sqrt(2.0 * np.array([p.w_pos] * 3 + [p.w_rot_free] * 3))}
        # r = Jdot qd - xdd* = Jdot qd - Kp e - Kd (v_d - v) - a_d, as R u.
        rows = np.arange(6)
        self._maps = {}
        for hold in (True, False):
            R = np.zeros((self.ROWS, _N_INPUTS))
            for j in range(3):
                R[j, b["e_pos"].start + j] = -kp6[hold][j]
                R[j, b["vel_d"].start + j] = -kd6[hold][j]
                R[j, b["acc_d"].start + j] = -1.0
                if hold:
                    R[3 + j, b["e_rot"].start + j] = -kp6[hold][3 + j]
                    R[3 + j, b["ang_vel_d"].start + j] = -kd6[hold][3 + j]
                    R[3 + j, b["ang_acc_d"].start + j] = -1.0
            R[rows, b["vel"].start + rows] = kd6[hold]
            R[rows, b["jdot_qd"].start + rows] = 1.0
            w = sw2[hold]
            # a scalar weight when uniform (a cheaper multiply per step)
            self._maps[hold] = (w[:, None] * R, float(w[0]) if np.all(w == w[0]) else w[:, None].copy())
        self._hold_always = p.hold_orientation

    def update(self, dyn: ArmDynamics, target: TaskTarget) -> None:
        """Residual and factor at the state of ``dyn`` (after :meth:`ArmDynamics.compute`) for ``target``.

        The orientation is held when the target has one and the mode holds it
        or the target requires it.
        """
        hold = target.rot is not None and (self._hold_always or target.orientation_required)
        _subtract(target.pos, dyn.pos, out=self._u_epos)
        nz = self._nz
        _copy_reference(self._u_vel, target.vel, nz, 0)
        _copy_reference(self._u_acc, target.acc, nz, 1)
        if hold:
            self._u_erot[:] = _log3(_dot(target.rot, dyn.rot.T, out=self._RRt))
            _copy_reference(self._u_angvel, target.ang_vel, nz, 2)
            _copy_reference(self._u_angacc, target.ang_acc, nz, 3)
        else:  # orientation free: only damp the angular velocity (gain kd_rot_free, in R)
            self._u_rot.fill(0.0)
            nz[2] = nz[3] = False
        self._u_jdqd[:] = dyn.Jdqd
        R, sw2 = self._maps[hold]
        R.dot(self._u, out=self._r)
        _multiply(dyn.J, sw2, out=self._F)


def _copy_reference(buf: np.ndarray, v: np.ndarray, nonzero: list[bool], i: int) -> None:
    """Copy a reference term into its slot, skipping the copy while it stays the shared zero.

    ``nonzero[i]`` remembers whether the slot holds anything but zeros.
    """
    if nonzero[i] or v is not ZERO3:
        buf[:] = v
        nonzero[i] = v is not ZERO3


class PostureTask:
    """The posture term: Hessian factor ``sqrt(2 w_post) I`` and gradient map ``L_post`` of ``w = [q, qd, 1]``.

    ``L_post = [2 w_post Kp_post I; 2 w_post Kd_post I; -2 w_post Kp_post q_post]`` (15, 7), so that
    ``L_post^T w = 2 w_post (Kp_post (q - q_post) + Kd_post qd)``. Both are constant for a mode and
    posture: :meth:`set_params` and :meth:`set_posture` write them into ``factor_out`` (7, 7) and
    ``gradient_out`` (15, 7), views of the :class:`Objective`'s matrix.
    """

    def __init__(self, factor_out: np.ndarray, gradient_out: np.ndarray) -> None:
        self._F = factor_out
        self._L = gradient_out
        self.q_posture = np.zeros(7)
        self._c_kp: float | None = None

    def set_params(self, p: ModeParams) -> None:
        """Write the factor and the gradient map of mode ``p``."""
        self._c_kp = 2.0 * p.w_posture * p.kp_posture
        c_kd = 2.0 * p.w_posture * p.kd("posture")
        eye = np.eye(7)
        self._F[:] = np.sqrt(2.0 * p.w_posture) * eye
        self._L[:7] = self._c_kp * eye
        self._L[7:14] = c_kd * eye
        self._L[14] = -self._c_kp * self.q_posture

    def set_posture(self, q_posture: np.ndarray) -> None:
        """Set the posture ``q_post`` (7,) [rad] (already checked finite)."""
        self.q_posture = q_posture
        if self._c_kp is not None:
            self._L[14] = -self._c_kp * q_posture


class TorqueTask:
    """The torque regularisation ``w_tau |tau|^2`` with the torques eliminated: ``tau = M qdd + c``.

    ``c = h + D qd`` [N m] (bias forces plus the joint damping MuJoCo applies
    as a passive force). The term is ``|sqrt(2 w_tau) (M qdd + c)|^2 / 2``: Hessian factor
    ``sqrt(2 w_tau) M`` (7, 7) written into ``factor_out`` and residual
    ``sqrt(2 w_tau) c`` (7,) into ``residual_out`` (views of the :class:`Objective`'s arrays).
    """

    def __init__(self, residual_out: np.ndarray, factor_out: np.ndarray) -> None:
        self._r = residual_out
        self._F = factor_out
        self._sw = 0.0

    def set_params(self, p: ModeParams) -> None:
        """Set the weight ``w_tau`` of mode ``p``."""
        self._sw = float(np.sqrt(2.0 * p.w_tau))

    def update(self, M: np.ndarray, c: np.ndarray) -> None:
        """Factor and residual at the mass matrix ``M`` (7, 7) and ``c = h + D qd`` (7,) [N m]."""
        _multiply(M, self._sw, out=self._F)
        _multiply(c, self._sw, out=self._r)


class Objective:
    """The QP objective over ``qdd``, stacked (see the module docstring).

    ``G`` (35, 7) ``= [F_post (7); F_ee (6); F_tau (7); L_post (15)]``,
    ``y`` (28,) ``= [s_ee (6); s_tau (7); q (7); qd (7); 1]``. :attr:`ee`,
    :attr:`torque` and :attr:`posture` write their blocks; :attr:`q`, :attr:`qd`
    and :attr:`w` (``[q, qd, 1]``) are views of ``y`` the controller fills with
    the state. Then ``H = F^T F`` with ``F = G[:20]`` (:attr:`F`, :attr:`Ft`)
    and ``g = L^T y`` with ``L = G[7:]`` (:attr:`Lt`).
    """

    def __init__(self) -> None:
        n_post, n_ee, n_tau, n_state = 7, EndEffectorTask.ROWS, 7, 15
        n_f = n_post + n_ee + n_tau
        self.G = np.zeros((n_f + n_state, 7))
        self.y = np.zeros(n_ee + n_tau + n_state)
        self.y[-1] = 1.0
        self.ee = EndEffectorTask(residual_out=self.y[:n_ee], factor_out=self.G[n_post:n_post + n_ee])
        self.torque = TorqueTask(residual_out=self.y[n_ee:n_ee + n_tau], factor_out=self.G[n_post + n_ee:n_f])
        self.posture = PostureTask(factor_out=self.G[:n_post], gradient_out=self.G[n_f:])
        s0 = n_ee + n_tau
        self.q, self.qd, self.w = self.y[s0:s0 + 7], self.y[s0 + 7:s0 + 14], self.y[s0:]
        self.F = self.G[:n_f]
        self.Ft = self.F.T
        self.Lt = self.G[n_post:].T

    def set_params(self, p: ModeParams) -> None:
        """Set the mode of every term."""
        self.ee.set_params(p)
        self.torque.set_params(p)
        self.posture.set_params(p)
