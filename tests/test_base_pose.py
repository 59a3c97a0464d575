"""The floating base's estimate from the pelvis IMU and leg kinematics (:mod:`heavylift.core.estimation.base_pose`)
against the simulator's truth over a knee bend, and proof that the estimator cannot see that truth."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.estimation.base_pose import BasePoseEstimator
from heavylift.sim.imu import NO_NOISE, ImuNoise
from standing_plant import drive, standing

#: the knee bend: knees +0.35 rad, hips and ankles -0.175 rad each (soles flat, pelvis upright), over
#: BEND s, then held to the end [s]
BEND, END, KNEE = 1.0, 1.5, 0.35


def _bend(noise: ImuNoise) -> dict[str, np.ndarray]:
    """Run the bend; per tick the estimate's error against the truth, the reset's frame offset removed."""
    s = standing(noise=noise)
    built = s.layout.built
    legs = built.spec.leg_joints
    knee = [built.joint_names.index(n) for n in legs[3::6]]
    hip = [built.joint_names.index(n) for n in legs[2::6]]
    ankle = [built.joint_names.index(n) for n in legs[4::6]]
    est = BasePoseEstimator(built)
    q, qdot = s.robot.read_encoders()
    first = est.update(q, qdot, s.robot.read_imu())
    offset = first.pos - s.truth()[0]
    z0 = s.truth()[0][2]
    pos, vel, ang, tilt = [], [], [], []
    for i in range(int(END / 0.001)):
        a = KNEE * 0.5 * (1 - np.cos(np.pi * min(i * 0.001 / BEND, 1.0)))
        ref = built.home.copy()
        ref[knee] += a
        ref[hip] -= a / 2
        ref[ankle] -= a / 2
        q, qdot = s.robot.read_encoders()
        state = est.update(q, qdot, s.robot.read_imu())
        p, quat, v, w = s.truth()
        pos.append(state.pos - offset - p)
        vel.append(state.lin_vel - v)
        ang.append(state.ang_vel - w)
        tilt.append(min(np.linalg.norm(state.quat - quat), np.linalg.norm(state.quat + quat)))  # ≈ angle / 2
        drive(s, ref)
    return {"pos": np.array(pos), "vel": np.array(vel), "ang": np.array(ang), "tilt": np.array(tilt),
            "drop": np.array(z0 - s.truth()[0][2]), "offset": offset}


@pytest.fixture(scope="module")
def exact():
    return _bend(NO_NOISE)


@pytest.fixture(scope="module")
def noisy():
    return _bend(ImuNoise())


def _figures(name, run):
    print(f"\n{name}: pelvis drop {1000 * run['drop']:.1f} mm; reset offset {np.round(1000 * run['offset'], 2)} mm; "
          f"position error max {np.round(1000 * np.abs(run['pos']).max(axis=0), 2)} mm, rms "
          f"{np.round(1000 * np.sqrt((run['pos'] ** 2).mean(axis=0)), 2)} mm; velocity error max "
          f"{np.round(1000 * np.abs(run['vel']).max(axis=0), 1)} mm/s, rms "
          f"{np.round(1000 * np.sqrt((run['vel'] ** 2).mean(axis=0)), 1)} mm/s; tilt error max "
          f"{2000 * run['tilt'].max():.2f} mrad")


def test_a_noiseless_imu_gives_the_truth_within_the_soles_compliance(exact):
    _figures("noiseless IMU", exact)
    assert exact["drop"] > 0.04  # the knees bent: the pelvis went down by centimetres
    assert exact["tilt"].max() < 1e-9  # the orientation is the IMU's
    # what remains is the soft contacts' give under the soles (sub-millimetre), not the kinematics
    assert np.abs(exact["pos"]).max() < 5e-4
    assert np.abs(exact["vel"]).max() < 5e-3
    assert np.abs(exact["ang"]).max() < 1e-9


def test_a_noisy_imu_costs_its_tilt_noise_times_the_legs_lever(noisy, exact):
    _figures("noisy IMU", noisy)
    noise = ImuNoise()
    lever = 1.02  # TALOS's pelvis above its soles [m]: the lever of an orientation error
    rms = np.sqrt((noisy["pos"] ** 2).mean(axis=0))
    assert np.all(rms[:2] < 3 * noise.orientation_std * lever)  # x, y: tilt noise through the lever
    assert np.abs(noisy["pos"]).max() < 6 * noise.orientation_std * lever + np.abs(exact["pos"]).max()
    assert np.abs(noisy["ang"]).max() < 6 * noise.gyro_std


def test_the_estimator_cannot_see_the_simulators_base():
    """Two plants that differ only in where the simulator has the base (0.5 m apart in x): the
    encoders and the IMU read the same (to the physics' rounding of a shifted floor contact), so the
    estimates agree to 1e-9, where the truths are 0.5 m apart."""
    a, b = standing(), standing()
    b.data.qpos[b.base_qpos] += 0.5
    import mujoco

    mujoco.mj_forward(b.scene.model, b.data)
    states = []
    for s in (a, b):
        est = BasePoseEstimator(s.layout.built)
        assert est.data is not s.data and est.model is not s.scene.model  # its own kinematic model
        for _ in range(50):
            q, qdot = s.robot.read_encoders()
            state = est.update(q, qdot, s.robot.read_imu())
            drive(s, s.layout.built.home)
        states.append(state)
    assert a.truth()[0][0] + 0.5 == pytest.approx(b.truth()[0][0], abs=1e-6)
    np.testing.assert_allclose(states[0].qpos(), states[1].qpos(), rtol=0, atol=1e-9)
    np.testing.assert_allclose(states[0].qvel(), states[1].qvel(), rtol=0, atol=1e-9)
