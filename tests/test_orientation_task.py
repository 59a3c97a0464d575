"""heavylift.core.tasks.orientation: a body's orientation task, and eq. 8 and the QP consuming it
from their task list like the palms and the CoM."""

import numpy as np
import pytest

from heavylift.core.control.whole_body import ControllerGains, HandTargets, WholeBodyController, default_tasks
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import BpbPlanner, ZPlanner
from heavylift.core.tasks.orientation import OrientationTask
from heavylift.exceptions import ModelError, ParameterError

BODY = "chest"  # the default robot's (kist19's) upper trunk link
SIDES = ("left", "right")


def _state(robot: RobotModel) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(5)
    return robot.home_pose() + rng.normal(0.0, 0.1, robot.num_joints), rng.normal(0.0, 0.3, robot.num_joints)


def _targets(robot: RobotModel, q: np.ndarray) -> HandTargets:
    robot.update(q, np.zeros_like(q))
    return HandTargets(position={s: robot.palm_position(s) + 0.02 for s in SIDES},
                       velocity={s: np.zeros(3) for s in SIDES},
                       rotation={s: np.eye(3) for s in SIDES})


def test_the_error_is_axis_angle_and_the_jacobian_maps_joint_rates_to_the_body_s_rate():
    """J_ω·q̇ is the body's angular velocity (the rotation's finite difference over 1 µs), and the
    error of a target turned by 0.01 rad about z from the body is (0, 0, 0.01) rad."""
    robot = RobotModel()
    task = OrientationTask(BODY)
    q, qdot = _state(robot)
    robot.update(q, qdot)
    r0 = robot.body_rotation(BODY).copy()
    jac = task.jacobian(robot)
    h = 1e-6
    robot.update(q + h * qdot, qdot)
    d_rot = (robot.body_rotation(BODY) - r0) / h @ r0.T  # skew(ω)
    omega = np.array([d_rot[2, 1], d_rot[0, 2], d_rot[1, 0]])
    assert np.linalg.norm(omega) > 0.05  # the trunk joints do turn the chest
    np.testing.assert_allclose(jac @ qdot, omega, atol=1e-5)
    robot.update(q, qdot)
    c, s = np.cos(0.01), np.sin(0.01)
    turned = OrientationTask(BODY, target=np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]) @ r0)
    np.testing.assert_allclose(turned.error(robot), [0.0, 0.0, 0.01], atol=1e-6)
    with pytest.raises(ModelError, match="no body named"):
        OrientationTask("no_such_link").jacobian(robot)


def test_eq8_adds_the_task_s_rows_to_its_torque():
    """With an orientation task after eq. 8's own, the torque grows by exactly J_ωᵀ(K·e − D·ė) of
    that task (to rounding): eq. 8 loops over its task list, the new task's rows included."""
    robot = RobotModel()
    gains = ControllerGains()
    stiff, damp = (80.0, 60.0, 40.0), (4.0, 3.0, 2.0)
    task = OrientationTask(BODY, stiff, damp)
    plain = WholeBodyController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass), 0.0)
    with_task = WholeBodyController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass), 0.0,
                                    tasks=[*default_tasks(gains), task])
    q, qdot = _state(robot)
    targets = _targets(robot, q)
    fz = robot.mass * 9.81
    tau_plain = plain.step(q, qdot, fz, targets, 0.0).copy()
    tau_plain_raw = plain.tau_unsaturated.copy()
    with_task.step(q, qdot, fz, targets, 0.0)
    robot.update(q, qdot)
    err = task.error(robot)
    assert np.linalg.norm(err) > 0.01  # the random pose turned the chest off upright
    jac = task.jacobian(robot)
    expected = tau_plain_raw + jac.T @ (np.asarray(stiff) * err - np.asarray(damp) * (jac @ qdot))
    np.testing.assert_allclose(with_task.tau_unsaturated, expected, rtol=1e-10, atol=1e-9)
    assert not np.allclose(with_task.tau_unsaturated, tau_plain)
    with pytest.raises(ParameterError, match="needs the tasks com"):
        WholeBodyController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass), 0.0,
                            tasks=default_tasks(gains)[:2])


def test_the_qp_adds_the_task_s_rows_to_its_cost():
    """The QP with an orientation task of weight w: H grows by w·J_ωᵀJ_ω and the task's reference
    acceleration is kp·e − kd·ė (its own gains), the rows after eq. 8's."""
    from heavylift.core.control.qp.controller import QpController, QpSettings
    from heavylift.robots.support import SupportRegion

    robot = RobotModel()
    gains = ControllerGains()
    task = OrientationTask(BODY, kp=50.0, kd=7.0, weight=3.0)

    def qp(tasks):
        return QpController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass), 0.0,
                            support=SupportRegion("plate", 0.3, None, None), settings=QpSettings(), tasks=tasks)

    base, extra = qp(None), qp([*default_tasks(gains), task])
    q, qdot = _state(robot)
    targets = _targets(robot, q)
    fz = robot.mass * 9.81
    base.step(q, qdot, fz, targets, 0.0)
    extra.step(q, qdot, fz, targets, 0.0)
    robot.update(q, qdot)
    jac = task.jacobian(robot)
    rows = extra.tasks.rows[task.name]
    assert rows.start == base.tasks.size  # after eq. 8's rows
    np.testing.assert_allclose(extra.H - base.H, 3.0 * jac.T @ jac, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(extra.task_acceleration[rows], 50.0 * task.error(robot) - 7.0 * (jac @ qdot),
                               rtol=1e-10, atol=1e-10)
