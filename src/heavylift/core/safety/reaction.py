"""The robot's own reaction in the base F/T reading: the force step its torque command explains.

The base F/T sensor carries the robot's weight plus the rate of change of its linear momentum
(the momentum theorem behind eq. 5): F = m·(c̈ − g) with m the robot's mass and c its CoM. A step
Δτ of the commanded joint torques changes the joint accelerations at once by Δq̈ = M(q)⁻¹·Δτ
(positions and velocities, hence the velocity terms of the dynamics, are continuous), hence the
force at the sensor, one control period later, by

    ΔF = m·J_c(q)·M(q)⁻¹·Δτ   [N]

(J_c the CoM Jacobian [m/rad], M the joint-space inertia [kg·m²], Δτ [N·m]). Such a step is real:
the friction compensator switching its feed-forward as a joint's velocity changes sign
(:mod:`heavylift.core.control.friction`), a grip, a phase change. It is neither a sensor bias nor a load
arriving through the palms, so the F/T step screen (:mod:`heavylift.core.safety.screens`) takes
it out of the jump before it judges one. Only the force is predicted: the moments would need the
angular momentum about the sensor, and the bias screen does not need them (a moment-only jump is
judged as before).

Computed only when a jump is seen (rare), from the controller's model and encoders: it costs one
composite-rigid-body pass and a small solve, never a tick of the common path.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.model import RobotModel, actuated_indices


class ReactionModel:
    """Predicts the base F/T force step of a commanded torque step, from the controller's model.

    Args:
        robot: the controller's model; its MJCF, its mass and its CoM Jacobian (at the state of
            its last update) are used, its data is left untouched.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = mujoco.MjData(robot.model)
        self._qadr, self._dadr = actuated_indices(robot.model, robot.joint_names)
        nv = robot.model.nv
        self._full = np.zeros((nv, nv))
        self._rhs = np.zeros(nv)
        self._make_m = getattr(mujoco, "mj_makeM", None) or mujoco.mj_crb
        self._new_full_m = not hasattr(self.data, "qM")

    def force_step(self, dtau: NDArray[np.float64]) -> NDArray[np.float64]:
        """ΔF = m·J_c·M⁻¹·Δτ [N] (3,) for a torque step ``dtau`` [N·m] over the mapped joints."""
        m, d, robot = self.model, self.data, self.robot
        d.qpos[:] = robot.data.qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        self._make_m(m, d)
        if self._new_full_m:
            mujoco.mj_fullM(m, d, self._full)
        else:  # MuJoCo 3.x: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(m, self._full, d.qM)
        self._rhs[:] = 0.0
        self._rhs[self._dadr] = dtau
        qdd = np.linalg.solve(self._full, self._rhs)[self._dadr]
        result: NDArray[np.float64] = robot.mass * (robot.com_jacobian @ qdd)
        return result
