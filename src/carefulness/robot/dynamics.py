"""Rigid-body dynamics of the arm with Pinocchio, parsed from the project's MJCF.

The MJCF of :mod:`carefulness.robot.model` is the only robot model: the
Pinocchio model here is ``pinocchio.buildModelFromMJCF`` of that text (which
also reads joint armature and damping). Whatever hangs on link7 (the gripper
with its fingers at rest, and a held cup) is a rigid payload: its mass, centre
of mass and inertia are taken from the compiled MuJoCo scene and added to
link7's inertia, so Pinocchio's ``M(q)`` and ``h(q, qd)`` equal MuJoCo's
``M`` and ``qfrc_bias`` restricted to the arm's dofs (exactly while the finger
joints are at rest).

Conventions: ``q`` [rad], ``qd`` [rad/s]; Jacobians are 6 x 7, rows
``[linear; angular]`` of the frame origin, expressed in the world frame
(Pinocchio's ``LOCAL_WORLD_ALIGNED``, MuJoCo's ``mj_jacSite``).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass

import mujoco
import numpy as np
import pinocchio as pin

from carefulness.errors import RobotModelError
from carefulness.robot.model import ARM_JOINTS, FLANGE_SITE, SPEED_LIMIT_NUMERIC, arm_mjcf
from carefulness.robot.scene import GRIPPER_PREFIX, Scene

__all__ = ["ArmDynamics", "DynTerms", "RigidPayload", "mujoco_arm_terms", "payload_from_mujoco"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
# Looked up once (compute runs at every control step).
_all_terms, _update_frame = pin.computeAllTerms, pin.updateFramePlacement
_frame_jacobian, _frame_acc = pin.getFrameJacobian, pin.getFrameClassicalAcceleration


@dataclass(frozen=True)
class RigidPayload:
    """A rigid body fixed to link7: mass [kg], com [m] and inertia about the com [kg m^2], in link7's frame."""

    mass: float
    com: np.ndarray
    inertia: np.ndarray

    def to_pinocchio(self) -> pin.Inertia:
        return pin.Inertia(float(self.mass), np.asarray(self.com, float), np.asarray(self.inertia, float))

    @staticmethod
    def zero() -> "RigidPayload":
        return RigidPayload(0.0, np.zeros(3), np.zeros((3, 3)))


def _body_in_frame(model: mujoco.MjModel, data: mujoco.MjData, body: int, frame_body: int) -> pin.Inertia:
    """Inertia of one MuJoCo body expressed in the frame of ``frame_body``."""
    R_f = data.xmat[frame_body].reshape(3, 3)
    p_f = data.xpos[frame_body]
    R_i = R_f.T @ data.ximat[body].reshape(3, 3)
    c = R_f.T @ (data.xipos[body] - p_f)
    inertia = R_i @ np.diag(model.body_inertia[body]) @ R_i.T
    return pin.Inertia(float(model.body_mass[body]), c, inertia)


def payload_from_mujoco(
    model: mujoco.MjModel, data: mujoco.MjData, root_body: str, frame_body: str = "link7"
) -> RigidPayload:
    """Composite rigid inertia of the subtree at ``root_body``, in ``frame_body``'s frame.

    ``data`` must hold positions (``mj_kinematics`` or ``mj_forward`` done);
    the subtree is frozen in its current configuration.
    """
    root = model.body(root_body).id
    fid = model.body(frame_body).id
    total = pin.Inertia.Zero()
    for b in range(model.nbody):
        a = b
        while a > root:
            a = model.body_parentid[a]
        if a == root:
            total += _body_in_frame(model, data, b, fid)
    return RigidPayload(total.mass, np.array(total.lever), np.array(total.inertia))


def _site_in_body(model: mujoco.MjModel, data: mujoco.MjData, site: str, body: str) -> pin.SE3:
    s, b = model.site(site).id, model.body(body).id
    R_b = data.xmat[b].reshape(3, 3)
    R = R_b.T @ data.site_xmat[s].reshape(3, 3)
    p = R_b.T @ (data.site_xpos[s] - data.xpos[b])
    return pin.SE3(R, p)


@dataclass
class DynTerms:
    """Dynamics and task-frame kinematics at one state (see the module docstring for frames).

    ``M`` (7, 7) [kg m^2]; ``h`` (7,) bias forces (Coriolis, centrifugal,
    gravity) [N m]; ``damping`` (7,) viscous coefficients [N m s/rad];
    ``J`` (6, 7); ``Jdqd`` (6,) = Jdot qd [m/s^2, rad/s^2]; ``pos`` (3,) [m];
    ``rot`` (3, 3); ``vel`` (6,) = J qd.
    """

    M: np.ndarray
    h: np.ndarray
    damping: np.ndarray
    J: np.ndarray
    Jdqd: np.ndarray
    pos: np.ndarray
    rot: np.ndarray
    vel: np.ndarray


class ArmDynamics:
    """Pinocchio model of the arm (from the MJCF) with a rigid payload on link7 and a tool frame.

    Parameters
    ----------
    mjcf:
        MJCF text of the arm alone (default :func:`carefulness.robot.model.arm_mjcf`).
    payload:
        Rigid payload on link7 (e.g. the gripper), in link7's frame.
    tool:
        Placement of the controlled tool frame in link7's frame (default: the flange site).
    """

    def __init__(
        self, mjcf: str | None = None, payload: RigidPayload | None = None, tool: pin.SE3 | None = None
    ) -> None:
        xml = mjcf if mjcf is not None else arm_mjcf()
        fd, path = tempfile.mkstemp(suffix=".xml")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(xml)
            self.model = pin.buildModelFromMJCF(path)
        except Exception as exc:  # pinocchio raises plain RuntimeError/ValueError
            raise RobotModelError(f"Pinocchio could not parse the arm MJCF: {exc}") from exc
        finally:
            os.unlink(path)
        names = tuple(self.model.names)[1:]
        if names != ARM_JOINTS or self.model.nv != 7:
            raise RobotModelError(f"expected the 7 arm joints {ARM_JOINTS} in the MJCF, got {names}")
        self.link7_joint = self.model.getJointId("joint7")
        self._link7_inertia = self.model.inertias[self.link7_joint].copy()
        if not self.model.existFrame(FLANGE_SITE):
            raise RobotModelError("the arm MJCF has no 'flange' site; rebuild it with build_arm_spec")
        self.flange_frame = self.model.getFrameId(FLANGE_SITE)
        flange = self.model.frames[self.flange_frame]
        tool_placement = tool if tool is not None else flange.placement
        self.tool_frame = self.model.addFrame(
            pin.Frame("tool", self.link7_joint, self.flange_frame, tool_placement, pin.FrameType.OP_FRAME)
        )
        self.fixed_payload = payload or RigidPayload.zero()
        self.extra_payload = RigidPayload.zero()
        self._apply_payload()
        self.data = self.model.createData()
        self._alloc()
        self._bind_data()
        self.damping = np.array(self.model.damping)
        self.q_min = np.array(self.model.lowerPositionLimit)
        self.q_max = np.array(self.model.upperPositionLimit)
        self.tau_max = np.array(self.model.effortLimit)
        mj = mujoco.MjModel.from_xml_string(xml)
        try:
            self.qd_max = np.array(mj.numeric(SPEED_LIMIT_NUMERIC).data)
        except KeyError as exc:
            raise RobotModelError(
                f"the arm MJCF has no numeric {SPEED_LIMIT_NUMERIC!r}; rebuild it with build_arm_spec"
            ) from exc

    @classmethod
    def from_scene(cls, scene: Scene, data: mujoco.MjData | None = None) -> "ArmDynamics":
        """Build from a :class:`~carefulness.robot.scene.Scene`: arm MJCF, gripper payload, tool at the pinch site.

        ``data`` gives the configuration of the gripper's fingers (default: the scene's home keyframe).
        """
        m = scene.model
        if data is None:
            data = mujoco.MjData(m)
            scene.reset(data)
        else:
            mujoco.mj_kinematics(m, data)
        payload = None
        if scene.with_gripper:
            payload = payload_from_mujoco(m, data, GRIPPER_PREFIX + "base_mount")
        tool = _site_in_body(m, data, scene.tool_site, "link7")
        return cls(arm_mjcf(), payload=payload, tool=tool)

    # -- payload ---------------------------------------------------------------------------------
    def _apply_payload(self) -> None:
        total = self._link7_inertia + self.fixed_payload.to_pinocchio() + self.extra_payload.to_pinocchio()
        self.model.inertias[self.link7_joint] = total

    def set_extra_payload(self, payload: RigidPayload | None) -> None:
        """Set (or clear with None) an extra payload on link7, e.g. a held cup, in link7's frame."""
        self.extra_payload = payload or RigidPayload.zero()
        self._apply_payload()

    def reset_data(self) -> None:
        """Fresh Pinocchio data and no extra payload (a reused model then behaves as a new one)."""
        self.set_extra_payload(None)
        self.data = self.model.createData()
        self._bind_data()

    # -- terms -----------------------------------------------------------------------------------
    def _alloc(self) -> None:
        """Preallocated outputs of :meth:`compute` (reused every call)."""
        self.M = np.zeros((7, 7))
        self._upper = np.triu(np.ones((7, 7), dtype=bool))

    def _bind_data(self) -> None:
        """Views of the Pinocchio data that :meth:`compute` reads (eigenpy hands out views of the data's
        own memory, valid as long as ``self.data``): looked up once, not at every step."""
        data = self.data
        self._Mu = data.M
        self.h = data.nle
        tool = data.oMf[self.tool_frame]
        self._tool_pos, self._tool_rot = tool.translation, tool.rotation

    def compute(
        self,
        q: np.ndarray,
        qd: np.ndarray,
        frame: int | None = None,
        M_out: np.ndarray | None = None,
        vel_out: np.ndarray | None = None,
    ) -> None:
        """One Pinocchio pass at ``(q, qd)``, results in place (the control hot path).

        ``pinocchio.computeAllTerms`` (forward kinematics with zero joint
        acceleration, joint Jacobians, CRBA, non-linear effects) then the
        tool frame's placement, Jacobian, velocity and classical acceleration
        (``LOCAL_WORLD_ALIGNED``). Afterwards: ``self.M`` (7, 7) symmetric
        (preallocated, overwritten), ``self.h`` (7,) (a view of ``data.nle``),
        ``self.J`` (6, 7), ``self.Jdqd`` (6,), ``self.vel`` (6,), ``self.pos``
        (3,), ``self.rot`` (3, 3). The arrays are valid until the next call.
        ``M_out`` (a (7, 7) array or view, e.g. a block of the QP's equality
        matrix) receives the symmetric M instead of ``self.M``; ``vel_out``
        (a contiguous (6,) array or view) receives ``vel = J qd`` (then
        ``self.vel`` is ``vel_out``; the same as Pinocchio's frame velocity up
        to rounding, without the extra Pinocchio call).
        """
        model, data = self.model, self.data
        fid = self.tool_frame if frame is None else frame
        # One call for M, h, the joint Jacobians and the joints' velocities and bias accelerations (cheaper
        # than CRBA, RNEA and forward kinematics called one by one; RNEA alone leaves data.a with gravity).
        _all_terms(model, data, q, qd)
        Mu = self._Mu  # upper triangle only
        M = self.M if M_out is None else M_out
        np.copyto(M, Mu.T)
        np.copyto(M, Mu, where=self._upper)
        oMf = _update_frame(model, data, fid)
        self.J = J = _frame_jacobian(model, data, fid, _LWA)
        # data.a holds the zero-acceleration (bias) accelerations, so the frame's classical
        # acceleration is Jdot qd.
        self.Jdqd = _frame_acc(model, data, fid, _LWA).vector
        if vel_out is None:
            self.vel = pin.getFrameVelocity(model, data, fid, _LWA).vector
        else:
            self.vel = np.dot(J, qd, out=vel_out)
        if fid == self.tool_frame:
            self.pos, self.rot = self._tool_pos, self._tool_rot
        else:
            self.pos, self.rot = oMf.translation, oMf.rotation

    def terms(self, q: np.ndarray, qd: np.ndarray, frame: int | None = None) -> DynTerms:
        """M, h, the tool frame's Jacobian, Jdot qd and pose at ``(q, qd)`` (fresh copies)."""
        self.compute(np.asarray(q, float), np.asarray(qd, float), frame)
        return DynTerms(
            M=self.M.copy(),
            h=np.array(self.h),
            damping=self.damping,
            J=np.array(self.J),
            Jdqd=np.array(self.Jdqd),
            pos=np.array(self.pos),
            rot=np.array(self.rot),
            vel=np.array(self.vel),
        )

    def frame_pose(self, q: np.ndarray, frame: int | None = None) -> pin.SE3:
        """World pose of the tool frame (or ``frame``) at ``q``."""
        fid = self.tool_frame if frame is None else frame
        pin.framesForwardKinematics(self.model, self.data, q)
        return self.data.oMf[fid].copy()


def mujoco_arm_terms(scene: Scene, data: mujoco.MjData, site: str = FLANGE_SITE) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """MuJoCo's mass matrix and bias forces restricted to the arm dofs, and the site's 6 x 7 Jacobian.

    Runs ``mj_forward`` on ``data``. Returns ``(M (7, 7), qfrc_bias (7,), J (6, 7))``.
    """
    m = scene.model
    mujoco.mj_forward(m, data)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, data, M)
    dof = scene.arm_dof_adr
    jacp = np.zeros((3, m.nv))
    jacr = np.zeros((3, m.nv))
    mujoco.mj_jacSite(m, data, jacp, jacr, m.site(site).id)
    J = np.vstack([jacp[:, dof], jacr[:, dof]])
    return M[np.ix_(dof, dof)], data.qfrc_bias[dof].copy(), J
