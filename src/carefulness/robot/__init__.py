"""The simulated KUKA LBR iiwa 14 with a Robotiq 2F-85: MJCF scene, Pinocchio model from the same MJCF,
QP torque controller and task layer. Import submodules directly; this file re-exports the main names."""

from carefulness.robot.controller import CAREFUL, NOT_CAREFUL, ControlOutput, ModeParams, QPController, TaskTarget, tilt_deg
from carefulness.robot.dynamics import ArmDynamics, DynTerms, RigidPayload, mujoco_arm_terms
from carefulness.robot.model import RobotModelError, arm_mjcf, build_arm_spec, load_facts
from carefulness.robot.scene import CUP, GRASP_ROT, TOOL_UP, CupGeometry, Scene, build_scene
from carefulness.robot.task import Segment, TaskParams, Trajectory, min_jerk, pick_and_place, point_to_point

__all__ = [
    "CAREFUL", "CUP", "GRASP_ROT", "NOT_CAREFUL", "TOOL_UP", "ArmDynamics", "ControlOutput", "CupGeometry",
    "DynTerms", "ModeParams", "QPController", "RigidPayload", "RobotModelError", "Scene", "Segment",
    "TaskParams", "TaskTarget", "Trajectory", "arm_mjcf", "build_arm_spec", "build_scene", "load_facts",
    "min_jerk", "mujoco_arm_terms", "pick_and_place", "point_to_point", "tilt_deg",
]
