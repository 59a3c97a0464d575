"""What the QP tests share: the pick-up's QP controller, and an independent reference for its
model's dynamics."""

from __future__ import annotations

import mujoco
import numpy as np

from heavylift.core.control.qp.controller import QpController
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import build_control_loop


def pickup_qp_controller(overrides: list[str]) -> QpController:
    """The QP controller of the Table 1 pick-up with ``overrides`` (``--set`` strings)."""
    config = load_scenario("pickup", ["controller.kind=qp", *overrides])
    ctrl = build_control_loop(config).loop.controller
    assert isinstance(ctrl, QpController)
    return ctrl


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
