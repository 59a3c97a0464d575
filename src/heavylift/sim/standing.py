"""Settling a robot on its **active** legs before the first tick (``build_robot(active_legs=True)``).

:func:`heavylift.sim.plant.settle_plant` holds the joints kinematically while the contacts come to
rest: with locked legs the robot is one rigid body and that works; with the legs as joints the
solver lets them fold under the held pose and the base falls (TALOS: 0.25 m down and 30° over in
0.3 s). Here the plant instead carries its own weight, as a robot's start-up servo loop does:
each tick the joint torques that hold the robot's gravity through both soles (least-norm sole
wrenches from the plant's bias forces and Jacobians) plus a stiff joint PD to the start pose.
Plant-side only (it reads the simulator's state, as a brake would hold it): never a controller.
"""

from __future__ import annotations

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.robots.build import BuiltRobot
from heavylift.sim.feet import BASE_FREE

#: the settle's joint gains: [N·m/rad], [N·m·s/rad]
SETTLE_KP, SETTLE_KD = 2000.0, 60.0


class LegHold:
    """The start-up hold of a plant whose robot stands on active legs (see the module docstring)."""

    def __init__(self, model: mujoco.MjModel, built: BuiltRobot, qpos_idx: NDArray[np.int_],
                 dof_idx: NDArray[np.int_], actuator_idx: NDArray[np.int_]) -> None:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, BASE_FREE)
        if jid < 0:
            raise ValueError(f"the plant has no free base joint '{BASE_FREE}' (support: feet)")
        self.model, self.built = model, built
        self.base = np.arange(model.jnt_dofadr[jid], model.jnt_dofadr[jid] + 6)
        self.qpos_idx, self.dof_idx, self.actuator_idx = qpos_idx, dof_idx, actuator_idx
        self.soles = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, s.body) for s in built.soles]
        self._jac = np.zeros((6 * len(self.soles), model.nv))

    def gravity_torques(self, data: mujoco.MjData) -> NDArray[np.float64]:
        """Joint torques [N·m] that carry the plant's bias forces through both soles (least-norm wrenches)."""
        for i, body in enumerate(self.soles):
            mujoco.mj_jacBody(self.model, data, self._jac[6 * i:6 * i + 3], self._jac[6 * i + 3:6 * i + 6], body)
        bias = data.qfrc_bias
        wrenches = np.linalg.lstsq(self._jac[:, self.base].T, bias[self.base], rcond=None)[0]
        return np.asarray(bias[self.dof_idx] - self._jac[:, self.dof_idx].T @ wrenches)

    def torques(self, data: mujoco.MjData, q_ref: NDArray[np.float64]) -> NDArray[np.float64]:
        """The hold's command: gravity through the soles plus the PD to ``q_ref`` [rad], saturated [N·m]."""
        q, qdot = data.qpos[self.qpos_idx], data.qvel[self.dof_idx]
        tau = self.gravity_torques(data) + SETTLE_KP * (q_ref - q) - SETTLE_KD * qdot
        return np.clip(tau, -self.built.torque_limit, self.built.torque_limit)

    def settle(self, data: mujoco.MjData, q_ref: NDArray[np.float64], seconds: float = 0.3) -> None:
        """Step the plant ``seconds`` [s] under the hold, then leave it with no command and the clock at 0.

        The last forward pass runs with the hold still on, so the sensors' first reading (the IMU's
        accelerometer, the ankle F/Ts) is the robot at rest, not the instant it would start to sag
        (as :func:`heavylift.sim.plant.settle_plant` does with ``powered``)."""
        for _ in range(int(round(seconds / self.model.opt.timestep))):
            data.ctrl[self.actuator_idx] = self.torques(data, q_ref)
            mujoco.mj_step(self.model, data)
        data.time = 0.0
        data.ctrl[self.actuator_idx] = self.torques(data, q_ref)
        mujoco.mj_forward(self.model, data)
        data.ctrl[self.actuator_idx] = 0.0
