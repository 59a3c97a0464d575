"""The plant's pelvis IMU: MuJoCo's IMU sensors on the base (:data:`heavylift.robots.build.IMU_SENSORS`)
with the F/T sensors' noise model, white Gaussian noise on every channel plus a constant bias.

What a real IMU's driver delivers (:class:`heavylift.core.robot_interface.ImuReading`): the orientation
of an attitude filter (here MuJoCo's ``framequat`` of the IMU site, turned by a small random
rotation of ``orientation_std`` per axis a sample), the gyro's rate with a constant bias, and the
accelerometer's specific force. Its random numbers come from the generator it is given: give it
one the F/T sensors do not draw from, so that reading the IMU or not never changes their noise
(or a run's bits).
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.robot_interface import ImuReading
from heavylift.exceptions import ModelError
from heavylift.robots.build import IMU_SENSORS


@dataclass(frozen=True)
class ImuNoise:
    """Noise of the IMU's channels: standard deviations per axis and sample, and the gyro's bias."""

    orientation_std: float = 0.002  #: [rad] per axis (an attitude filter's jitter)
    gyro_std: float = 0.004  #: [rad/s]
    accel_std: float = 0.04  #: [m/s²]
    gyro_bias: tuple[float, float, float] = (0.0, 0.0, 0.0)  #: [rad/s]

    def __post_init__(self) -> None:
        for name in ("orientation_std", "gyro_std", "accel_std"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise ValueError(f"imu noise {name}: must be a finite number >= 0, got {value!r}")


#: A noiseless IMU (the estimator's tests against the truth use both).
NO_NOISE = ImuNoise(0.0, 0.0, 0.0)


class ImuSensor:
    """The pelvis IMU of a plant whose model carries :data:`IMU_SENSORS`."""

    def __init__(self, model: mujoco.MjModel, noise: ImuNoise, rng: np.random.Generator) -> None:
        adr = []
        for name in IMU_SENSORS:
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if sid < 0:
                raise ModelError(f"the plant has no IMU sensor '{name}' (a robot compiled by build_robot has it)")
            adr.append(int(model.sensor_adr[sid]))
        self._quat, self._gyro, self._accel = adr
        self.noise = noise
        self._rng = rng

    def read(self, data: mujoco.MjData) -> ImuReading:
        n = self.noise
        quat = data.sensordata[self._quat:self._quat + 4].copy()
        gyro = data.sensordata[self._gyro:self._gyro + 3] + np.asarray(n.gyro_bias)
        accel = data.sensordata[self._accel:self._accel + 3].copy()
        if n.orientation_std > 0:
            quat = _turned(quat, self._rng.normal(0.0, n.orientation_std, 3))
        if n.gyro_std > 0:
            gyro = gyro + self._rng.normal(0.0, n.gyro_std, 3)
        if n.accel_std > 0:
            accel = accel + self._rng.normal(0.0, n.accel_std, 3)
        return ImuReading(quat, gyro, accel, float(data.time))


def _turned(quat: NDArray[np.float64], rotvec: NDArray[np.float64]) -> NDArray[np.float64]:
    """``quat`` followed by the rotation ``rotvec`` [rad] in its own frame."""
    small = np.zeros(4)
    angle = float(np.linalg.norm(rotvec))
    mujoco.mju_axisAngle2Quat(small, rotvec / angle if angle > 0 else np.array([1.0, 0.0, 0.0]), angle)
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, quat, small)
    return out
