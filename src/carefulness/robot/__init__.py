"""The simulated KUKA LBR iiwa 14 with a Robotiq 2F-85 that picks and places a cup, careful or not.

Import the submodules directly (this file imports nothing, so importing one
submodule does not load the others):

- :mod:`~carefulness.robot.model`: the arm's MJCF, generated from ``iiwa14.yaml``;
- :mod:`~carefulness.robot.cup`, :mod:`~carefulness.robot.liquid`: the cup and
  the sphere proxy of the water in it;
- :mod:`~carefulness.robot.ik`, :mod:`~carefulness.robot.scene`: the workcell
  (arm, gripper, table, shelf, cup) and its keyframes;
- :mod:`~carefulness.robot.calibration`: the proxy's spill angle against water;
- :mod:`~carefulness.robot.dynamics`: Pinocchio, parsed from the same MJCF;
- :mod:`~carefulness.robot.modes`: the handling modes' gains (from the config);
- :mod:`~carefulness.robot.qp`: the torque controller (tasks, limits, QP);
- :mod:`~carefulness.robot.trajectory`: the tool's reference motions;
- :mod:`~carefulness.robot.pick_place`: one simulated pick and place, as data.

Nothing here writes files or imports :mod:`carefulness.record`.
"""
