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
it out of the jump before it judges one. Only the force is predicted from the command.

The same momentum theorem reads the step off the encoders instead of the command: ΔF = m·J_c·Δq̈ with
Δq̈ the change of the joint accelerations the encoders saw over the last two periods, and the
moments with it, ΔM = Σ_b (c_b − o) × m_b·Δa_b + I_b·Δα_b about the sensor
(:meth:`ReactionModel.wrench_of_acceleration`). That covers what no command explains — a joint
running onto its stop (the stop decelerates the trunk within a few ms: G1's waist pitch at 0.34
rad/s steps F_x by 44 N), an impact (Table 2's gripper on the handle: F_z +726 N, M_y +31 N·m in
one tick, predicted +716 N, +42 N·m) — and a sensor bias still moves neither.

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

    def force_of_acceleration(self, dqdd: NDArray[np.float64]) -> NDArray[np.float64]:
        """ΔF = m·J_c·Δq̈ [N] (3,) for a change ``dqdd`` [rad/s²] of the mapped joints' accelerations (the
        CoM Jacobian at the controller model's last update)."""
        robot = self.robot
        result: NDArray[np.float64] = robot.mass * (robot.com_jacobian @ dqdd)
        return result

    def wrench_of_acceleration(self, dqdd: NDArray[np.float64], height: float) -> NDArray[np.float64]:
        """The base wrench step (ΔF [N], ΔM [N·m]) (6,) of a change ``dqdd`` [rad/s²] of the mapped
        joints' accelerations, the moment about the sensor's point (0, 0, ``height``) [m]: the rate of
        each body's momentum, ΔF = Σ_b m_b·J_p,b·Δq̈ (= m·J_c·Δq̈), ΔM = Σ_b (c_b − o) × m_b·J_p,b·Δq̈
        + I_b·J_ω,b·Δq̈ (the velocity terms are continuous). At the controller model's last pose."""
        m, d, robot = self.model, self.data, self.robot
        d.qpos[:] = robot.data.qpos
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        v = np.zeros(m.nv)
        v[self._dadr] = dqdd
        origin = np.array([0.0, 0.0, height])
        force, moment = np.zeros(3), np.zeros(3)
        jacp, jacr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        for body in range(1, m.nbody):
            mass = float(m.body_mass[body])
            if mass <= 0.0:
                continue
            mujoco.mj_jacBodyCom(m, d, jacp, jacr, body)
            linear = mass * (jacp @ v)
            frame = d.ximat[body].reshape(3, 3)
            force += linear
            moment += np.cross(d.xipos[body] - origin, linear) + frame @ (m.body_inertia[body] * (frame.T @ (jacr @ v)))
        return np.concatenate([force, moment])
