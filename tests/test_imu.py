"""The plant's pelvis IMU (:mod:`heavylift.sim.imu`): the simulator's base through its noise model."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.sim.imu import NO_NOISE, ImuNoise, ImuSensor
from standing_plant import standing


@pytest.fixture(scope="module")
def plant():
    return standing()


def test_a_noiseless_imu_reads_the_base_as_the_simulator_has_it(plant):
    reading = plant.robot.read_imu()
    _, quat, _, omega = plant.truth()
    np.testing.assert_allclose(reading.quat, quat, atol=1e-12)  # the IMU's axes are the base's
    np.testing.assert_allclose(reading.gyro, omega, atol=1e-12)
    # at rest on the floor the accelerometer reads the floor's push: g up, in the base frame
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, quat)
    assert rot.reshape(3, 3) @ reading.accel == pytest.approx([0.0, 0.0, 9.81], abs=0.05)
    assert reading.time == plant.data.time


def test_the_noise_has_the_stated_deviations_and_bias(plant):
    noise = ImuNoise(orientation_std=0.003, gyro_std=0.01, accel_std=0.05, gyro_bias=(0.002, 0.0, -0.001))
    imu = ImuSensor(plant.scene.model, noise, np.random.default_rng(5))
    exact = ImuSensor(plant.scene.model, NO_NOISE, np.random.default_rng(0)).read(plant.data)
    samples = [imu.read(plant.data) for _ in range(4000)]
    gyro = np.array([s.gyro for s in samples]) - exact.gyro
    accel = np.array([s.accel for s in samples]) - exact.accel
    np.testing.assert_allclose(gyro.mean(axis=0), noise.gyro_bias, atol=4 * noise.gyro_std / np.sqrt(4000))
    np.testing.assert_allclose(gyro.std(axis=0), noise.gyro_std, rtol=0.1)
    np.testing.assert_allclose(accel.std(axis=0), noise.accel_std, rtol=0.1)
    turn = np.zeros((len(samples), 3))
    for i, s in enumerate(samples):
        mujoco.mju_subQuat(turn[i], s.quat, exact.quat)
    np.testing.assert_allclose(turn.std(axis=0), noise.orientation_std, rtol=0.1)
    assert np.allclose([np.linalg.norm(s.quat) for s in samples], 1.0, atol=1e-12)
