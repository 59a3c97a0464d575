"""Where friction holds the CoM back: the friction-held sections of a run log, and their numbers.

The paper's experiment (Sec. 5.2, Figs. 10–11) reports "sections where the robot CoM does not
reach the desired position because of the static friction and kinetic friction". We find them
in a log from what a robot's own encoders show: a tick is *friction-held* when

* it lies after the first task segment (the settle, during which nothing is asked to move),
* the joints that move the CoM forward and back, the trunk pitch joints (:func:`pitch_joints`:
  the trunk joints whose axis is the base's y axis at the model's rest pose), all turn slower
  than the breakaway (Stribeck) velocity v_s of the friction model, and
* the robot CoM's x error |x_d − x| (eq. 6's desired against the encoders' CoM) exceeds
  :data:`ERROR_FLOOR_M`: the CoM is asked to move, and does not.

The same definition applies to a run without friction, where it finds the (short, small-error)
stretches in which the CoM spring balances the palm springs at rest.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.robots.layout import RobotLayout
from heavylift.scenario.schema import Scenario

#: A trunk joint is a pitch joint when its axis is within this angle of the base's y axis [deg].
PITCH_AXIS_DEG = 10.0
#: CoM x error below which the CoM counts as on its reference [m].
ERROR_FLOOR_M = 0.001


def com_x_error(log: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Desired (eq. 6) minus actual robot CoM x, per tick [m]."""
    return log["com_desired"][:, 0].astype(float) - log["com"][:, 0].astype(float)


def pitch_joints(robot: RobotLayout) -> tuple[int, ...]:
    """Indices (paper order) of the robot's trunk joints whose axis lies along the base's y axis
    (within :data:`PITCH_AXIS_DEG`) at the model's rest pose: the joints whose rotation moves the
    robot CoM in x most."""
    import mujoco

    model = robot.model()
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    out = []
    for name in robot.spec.trunk:
        axis = data.xaxis[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]
        if abs(float(axis[1])) >= math.cos(math.radians(PITCH_AXIS_DEG)):
            out.append(robot.joint_names.index(name))
    return tuple(out)


def friction_held(log: dict[str, NDArray[Any]], breakaway_velocity: float, start_s: float,
                  com_joints: tuple[int, ...], error_floor: float = ERROR_FLOOR_M) -> NDArray[np.bool_]:
    """Mask of the friction-held ticks (see the module doc).

    Args:
        log: the run log (``t``, ``qdot``, ``com``, ``com_desired``).
        breakaway_velocity: v_s of the friction model [rad/s].
        start_s: time from which the robot is asked to move [s] (the end of the settle).
        com_joints: the trunk pitch joints (:func:`pitch_joints`), paper-order indices.
        error_floor: CoM x error that counts as a lag [m].
    """
    t = log["t"].astype(float)
    cols = list(com_joints)
    still = (np.abs(log["qdot"][:, cols].astype(float)) < breakaway_velocity).all(axis=1)
    error = np.abs(com_x_error(log))
    return (t >= start_s) & still & (error > error_floor)


def friction_summary(log: dict[str, NDArray[Any]], config: Scenario, start_s: float,
                     robot: RobotLayout | None = None) -> dict[str, Any]:
    """The summary numbers of the friction-held sections, beside the whole run's CoM x error.

    Keys: ``friction_enabled``, ``friction_compensation``, ``friction_held_time_s`` (total time
    held [s]), ``friction_held_com_err_mean_m`` / ``_max_m`` (|x_d − x| over the held ticks [m]),
    ``com_x_err_mean_m`` / ``_max_m`` (over every tick after the settle [m]).
    """
    t = log["t"].astype(float)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    joints = pitch_joints(robot if robot is not None else robot_of_config(config))  # robot: the run's own
    held = friction_held(log, config.friction.stribeck_velocity, start_s, joints)
    error = np.abs(com_x_error(log))
    active = (t >= start_s) & np.isfinite(error)
    held &= np.isfinite(error)

    def stat(values: NDArray[np.float64], how: str) -> float:
        if not values.size:
            return math.nan
        return float(values.mean() if how == "mean" else values.max())

    return {
        "friction_enabled": bool(config.friction.enabled),
        "friction_compensation": bool(config.friction_compensation.enabled),
        "friction_held_time_s": float(held.sum() * dt),
        "friction_held_com_err_mean_m": stat(error[held], "mean"),
        "friction_held_com_err_max_m": stat(error[held], "max"),
        "com_x_err_mean_m": stat(error[active], "mean"),
        "com_x_err_max_m": stat(error[active], "max"),
    }


def robot_of_config(config: Scenario) -> RobotLayout:
    """The robot a resolved scenario names (``robot.spec``, ``robot.model``)."""
    from heavylift.core.model import layout_for

    return layout_for(config.robot.spec, config.robot.model)


def is_friction_study(config: Scenario) -> bool:
    """Whether a run's summary and figures carry the friction numbers: friction or its
    compensation is on, or the tasks command a gripper (the Table 2 experiment)."""
    return bool(config.friction.enabled or config.friction_compensation.enabled
                or any(task.grip is not None for task in config.tasks))
