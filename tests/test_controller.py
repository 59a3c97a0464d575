"""WholeBodyController: eq. 8 term by term against a plain re-implementation."""

import numpy as np
import pytest

from conftest import random_poses
from heavylift.core.control.whole_body import ControllerGains, HandTargets, WholeBodyController, orientation_error
from heavylift.core.estimation.mass import MassEstimator
from heavylift.exceptions import ParameterError
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import BpbPlanner, ZPlanner, compensated_reference
from heavylift.core.planning.sequencer import FINGERS_FORWARD, rotation_y

G = 9.81


def _rotation(axis, angle):
    axis = np.asarray(axis, float) / np.linalg.norm(axis)
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * k @ k


@pytest.mark.parametrize("angle", [1e-3, 0.1, 0.5])
def test_orientation_error_is_axis_times_sine_of_angle(angle):
    axis = np.array([0.3, -0.5, 0.8]) / np.linalg.norm([0.3, -0.5, 0.8])
    base = rotation_y(0.4)
    desired = _rotation(axis, angle) @ base
    err = orientation_error(base, desired)
    assert np.allclose(err, axis * np.sin(angle), atol=1e-12)


def _controller(robot, tau=0.0, soft_start_s=1e-3, posture=0.0):
    gains = ControllerGains(posture_stiffness=posture)
    return WholeBodyController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass, 2.0, 1e-3),
                               smoothing_tau=tau, soft_start_s=soft_start_s), gains


def test_torques_equal_eq8_written_out():
    robot = RobotModel()
    ctrl, gains = _controller(robot)
    rng = np.random.default_rng(4)
    q = random_poses(robot, 1, seed=4, shrink=0.3)[0]
    qdot = rng.normal(0, 0.3, 19)
    robot.update(q, qdot)
    targets = HandTargets(
        position={s: robot.palm_position(s) + rng.normal(0, 0.01, 3) for s in ("left", "right")},
        velocity={s: rng.normal(0, 0.05, 3) for s in ("left", "right")},
        rotation={s: FINGERS_FORWARD for s in ("left", "right")},
    )
    m_rob = robot.mass
    f_z = (m_rob + 7.0) * G  # as if 7 kg hung in the palms
    ctrl.estimator.update(f_z)  # tick 1: fills the filter a little
    ctrl.step(q, qdot, f_z, targets, epsilon=1.0)  # tick 2: past the soft start
    tau = ctrl.step(q, qdot, f_z, targets, epsilon=0.7)
    m_obj = ctrl.mass_estimate
    assert 0 < m_obj < 7

    robot.update(q, qdot)
    expected = robot.gravity - gains.joint_damping * qdot + gains.posture_stiffness * (robot.home_pose() - q)
    k_t, d_t = np.array(gains.hand_stiffness), np.array(gains.hand_damping)
    for s in ("left", "right"):
        jac = robot.palm_jacobian[s]
        error = np.r_[targets.position[s] - robot.palm_position(s),
                      orientation_error(robot.palm_rotation(s), targets.rotation[s])]
        rate = jac @ qdot - np.r_[targets.velocity[s], 0, 0, 0]
        expected += jac.T @ (k_t * error - d_t * rate)
        expected += 0.7 * jac[:3].T @ np.array([0, 0, m_obj * G / 2])  # epsilon * g_obj
    x_obj = 0.5 * (robot.palm_position("left")[0] + robot.palm_position("right")[0])
    z_obj = 0.5 * (robot.palm_position("left")[2] + robot.palm_position("right")[2])
    x_d = compensated_reference(BpbPlanner().x_target(x_obj), x_obj, m_obj, m_rob)  # tau = 0: no lag
    com_d = np.array([x_d, 0.0, ZPlanner().z_target(z_obj)])
    expected += robot.com_jacobian.T @ (np.array(gains.com_stiffness) * (com_d - robot.com)
                                        - np.array(gains.com_damping) * robot.com_velocity)
    expected = np.clip(expected, -robot.torque_limit, robot.torque_limit)
    assert np.abs(tau - expected).max() < 1e-12 * max(1.0, np.abs(expected).max())


def test_torques_saturate_at_the_actuator_limits():
    robot = RobotModel()
    ctrl, _ = _controller(robot)
    q = robot.home_pose()
    robot.update(q, np.zeros(19))
    far = {s: robot.palm_position(s) + np.array([5.0, 0, 0]) for s in ("left", "right")}
    targets = HandTargets(position=far, velocity={s: np.zeros(3) for s in far},
                          rotation={s: FINGERS_FORWARD for s in far})
    for _ in range(3):
        tau = ctrl.step(q, np.zeros(19), robot.mass * G, targets, 0.0)
    assert np.all(np.abs(tau) <= robot.torque_limit + 1e-12)
    assert np.any(np.isclose(np.abs(tau), robot.torque_limit))
    assert np.any(np.abs(ctrl.tau_unsaturated) > robot.torque_limit)


def test_without_a_planner_there_is_no_com_task():
    robot = RobotModel()
    with_none = WholeBodyController(robot, None, ZPlanner(), ControllerGains(posture_stiffness=0),
                                    MassEstimator(robot.mass), smoothing_tau=0.0)
    q = robot.home_pose()
    robot.update(q, np.zeros(19))
    hold = {s: robot.palm_position(s).copy() for s in ("left", "right")}
    targets = HandTargets(position=hold, velocity={s: np.zeros(3) for s in hold},
                          rotation={s: robot.palm_rotation(s).copy() for s in hold})
    tau = with_none.step(q, np.zeros(19), robot.mass * G, targets, 0.0)
    assert np.allclose(tau, robot.gravity, atol=1e-9)  # at rest on target: gravity compensation only
    assert np.isnan(with_none.com_desired).all()


@pytest.mark.parametrize("tau", [0.0, 0.05, 0.5])
def test_smoothing_lags_the_reference_by_tau(tau):
    """Eq. 6 delays the eq. 4 reference by τ: the mean delays of cascaded lags add up.

    A 20 kg step on the sensor reaches eq. 4 through the mass estimator's own low-pass, then
    eq. 6's lag. The mean delay of a step response, ∫(1 − s(t)) dt for the normalised response
    s, is τ for a first-order lag, so the desired CoM's mean delay exceeds the reference's by τ.
    """
    robot = RobotModel()
    ctrl, _ = _controller(robot, tau=tau)
    q = robot.home_pose()
    robot.update(q, np.zeros(19))
    hold = {s: robot.palm_position(s).copy() for s in ("left", "right")}
    targets = HandTargets(position=hold, velocity={s: np.zeros(3) for s in hold},
                          rotation={s: FINGERS_FORWARD for s in hold})
    ctrl.step(q, np.zeros(19), robot.mass * G, targets, 0.0)
    start = ctrl.com_desired[0]
    heavy = (robot.mass + 20) * G  # a 20 kg step on the sensor
    n, dt = 8000, 1e-3
    reference, desired = np.empty(n), np.empty(n)
    for k in range(n):
        ctrl.step(q, np.zeros(19), heavy, targets, 0.0)
        reference[k], desired[k] = ctrl.com_reference_x, ctrl.com_desired[0]
    final = reference[-1]
    assert final < start - 0.05  # eq. 4 moves the robot CoM back for the heavier total
    assert desired[-1] == pytest.approx(final, abs=1e-6)  # settled after 8 s

    def mean_delay(signal):
        return float(np.sum(1.0 - (signal - start) / (final - start)) * dt)

    assert mean_delay(desired) - mean_delay(reference) == pytest.approx(tau, abs=1.5e-3)


def test_bad_gains_name_the_field():
    with pytest.raises(ParameterError, match=r"controller\.hand_stiffness"):
        ControllerGains(hand_stiffness=(1, 2, 3))
    with pytest.raises(ParameterError, match=r"controller\.joint_damping"):
        ControllerGains(joint_damping=-1.0)
