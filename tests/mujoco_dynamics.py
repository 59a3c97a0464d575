"""An independent reference for the controller model's dynamics, shared by the QP tests."""

from __future__ import annotations

import mujoco
import numpy as np


def independent_dynamics(robot, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) [kg·m²] and C(q,q̇)q̇ + g(q) [N·m] of a ``RobotModel``, in paper order, from a fresh
    MjData (``mj_forward``: no state shared with the controller's own data)."""
    model = robot.model
    data = mujoco.MjData(model)
    qadr, dadr = robot._qadr, robot._dadr
    data.qpos[qadr] = q
    data.qvel[dadr] = qdot
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, full, data.qM)
    else:
        mujoco.mj_fullM(model, data, full)
    return full[np.ix_(dadr, dadr)], data.qfrc_bias[dadr].copy()
