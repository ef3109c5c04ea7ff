"""The arm's torque controller: one dense QP per control step (paper Eq. 4 to 7), solved by ProxSuite.

- :mod:`~carefulness.robot.qp.tasks`: the objective's terms over the joint
  accelerations (the end-effector task of paper Eq. 7, the posture task, the
  torque regularisation) and how they are stacked;
- :mod:`~carefulness.robot.qp.limits`: joint position and speed limits as
  acceleration bounds, and the torque box;
- :mod:`~carefulness.robot.qp.controller`: :class:`QPController` (equations of
  motion as equalities, the terms and limits above, the fallback law).

Import the submodules directly. The numeric core: no file I/O here.
"""
