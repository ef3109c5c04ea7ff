"""Shared helper for the robot tests: run the controller in MuJoCo physics, one step per control period (the scene's timestep)."""

from __future__ import annotations

import warnings
from dataclasses import dataclass, field

import mujoco
import numpy as np

from carefulness.robot.qp.controller import QPController
from carefulness.robot.dynamics import ArmDynamics
from carefulness.robot.scene import TOOL_UP, Scene, build_scene, tilt_deg


@dataclass
class Sim:
    scene: Scene
    dyn: ArmDynamics
    data: mujoco.MjData = field(init=False)

    def __post_init__(self) -> None:
        self.data = mujoco.MjData(self.scene.model)
        self.scene.reset(self.data)

    @property
    def q(self) -> np.ndarray:
        return self.data.qpos[self.scene.arm_qpos_adr].copy()

    @property
    def qd(self) -> np.ndarray:
        return self.data.qvel[self.scene.arm_dof_adr].copy()

    def tool(self) -> tuple[np.ndarray, np.ndarray]:
        s = self.data.site(self.scene.tool_site)
        return s.xpos.copy(), s.xmat.reshape(3, 3).copy()

    def run(self, ctrl: QPController, target_fn, n: int, gripper_fn=None) -> dict:
        m, d, sc = self.scene.model, self.data, self.scene
        log = {"tau": [], "q": [], "tilt": [], "fallback": 0}
        for k in range(n):
            target = target_fn(k * m.opt.timestep)
            out = ctrl.step(self.q, self.qd, target)
            assert np.all(np.isfinite(out.tau))
            d.ctrl[sc.arm_actuators] = out.tau
            if gripper_fn is not None:
                d.ctrl[sc.gripper_actuator] = gripper_fn(k * m.opt.timestep)
            mujoco.mj_step(m, d)
            log["tau"].append(out.tau)
            log["q"].append(self.q)
            log["tilt"].append(tilt_deg(self.tool()[1], TOOL_UP))
            log["fallback"] += out.fallback
        return {k: np.array(v) if isinstance(v, list) else v for k, v in log.items()}


def make_sim(with_cup: bool = False) -> Sim:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        scene = build_scene(with_cup=with_cup)
    return Sim(scene, ArmDynamics.from_scene(scene))
