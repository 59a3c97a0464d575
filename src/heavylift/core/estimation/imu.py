"""One sample of a pelvis IMU, as a robot's driver delivers it (:class:`ImuReading`): what the base
estimate (:mod:`heavylift.core.estimation.base_pose`) reads, through
:class:`heavylift.core.robot_interface.ImuInterface`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class ImuReading:
    """One sample of the pelvis IMU (an orientation filter's output and the raw rates).

    ``quat``: the IMU frame's orientation in a gravity-aligned world frame (w, x, y, z) [-];
    ``gyro``: angular velocity in the IMU frame [rad/s]; ``accel``: specific force (acceleration
    less gravity) in the IMU frame [m/s²]; ``time`` [s].
    """

    quat: NDArray[np.float64]
    gyro: NDArray[np.float64]
    accel: NDArray[np.float64]
    time: float
