"""heavylift.core.tasks.stack: a list of task objects stacked once (the model's own Jacobian for eq. 8's list)."""

import numpy as np
import pytest

from heavylift.core.control.whole_body import ControllerGains
from heavylift.core.model import RobotModel
from heavylift.core.tasks.stack import ComTask, PalmTask, TaskStack
from heavylift.exceptions import ParameterError


def test_the_stack_lays_the_tasks_out_as_the_models_jacobian():
    g = ControllerGains()
    stack = TaskStack([PalmTask("left", g.hand_stiffness, g.hand_damping),
                       PalmTask("right", g.hand_stiffness, g.hand_damping), ComTask(g.com_stiffness, g.com_damping)])
    robot = RobotModel()
    robot.update(robot.home_pose(), np.zeros(robot.num_joints))
    assert stack.size == robot.jacobian.shape[0]
    # the rows of each task are the rows of its own Jacobian in the stacked one
    assert np.array_equal(robot.jacobian[stack.rows["left_palm"]], robot.palm_jacobian["left"])
    assert np.array_equal(robot.jacobian[stack.rows["right_palm"]], robot.palm_jacobian["right"])
    assert np.array_equal(robot.jacobian[stack.rows["com"]], robot.com_jacobian)
    assert stack.stiffness[stack.rows["com"]].tolist() == list(g.com_stiffness)
    assert stack.rotation_rows("right") == [9, 10, 11] and stack.position_rows("right") == slice(6, 9)


def test_a_stack_in_another_order_takes_each_task_s_own_rows():
    """The stack is a list: in another order each task's rows hold its own Jacobian (copied from the
    model's), not the model's rows at that place; duplicates, wrong gains, other priorities refused."""
    g = ControllerGains()
    left = PalmTask("left", g.hand_stiffness, g.hand_damping)
    right = PalmTask("right", g.hand_stiffness, g.hand_damping)
    com = ComTask(g.com_stiffness, g.com_damping, weight=4.0)
    stack = TaskStack([com, right, left])
    robot = RobotModel()
    robot.update(robot.home_pose() + 0.1, np.zeros(robot.num_joints))
    jac = stack.jacobian(robot)
    assert not stack.is_model_layout and jac is not robot.jacobian
    assert np.array_equal(jac[stack.rows["com"]], robot.com_jacobian)
    assert np.array_equal(jac[stack.rows["right_palm"]], robot.palm_jacobian["right"])
    assert np.array_equal(jac[stack.rows["left_palm"]], robot.palm_jacobian["left"])
    assert stack.weights.tolist() == [4.0] * 3 + [1.0] * 12  # each row its task's weight (TSID's)
    with pytest.raises(ParameterError, match="unique"):
        TaskStack([left, left, com])
    with pytest.raises(ParameterError, match="6 values"):
        TaskStack([PalmTask("left", (1.0,), g.hand_damping), right, com])
    with pytest.raises(ParameterError, match="priority"):
        TaskStack([left, right, ComTask(g.com_stiffness, g.com_damping, priority=0)])


def test_each_task_s_error_and_jacobian_are_the_rows_eq8_tracks():
    """A task object's error and Jacobian (mink's style) are the rows of eq. 8's stacked tick: the
    palms' errors to the targets, the CoM's to the chain's reference, the posture spring's torque."""
    from heavylift.core.control.whole_body import HandTargets, WholeBodyController
    from heavylift.core.estimation.mass import MassEstimator
    from heavylift.core.planning.com_planners import BpbPlanner, ZPlanner
    from heavylift.core.tasks.registry import TASK_CLASSES

    robot = RobotModel()
    ctrl = WholeBodyController(robot, BpbPlanner(), ZPlanner(), ControllerGains(), MassEstimator(robot.mass), 0.0)
    q = robot.home_pose() + 0.05
    qdot = np.linspace(-0.2, 0.2, robot.num_joints)
    robot.update(q, qdot)
    rng = np.random.default_rng(3)
    targets = HandTargets(position={s: p + rng.normal(0, 0.03, 3) for s, p in zip(("left", "right"),
                                                                                  robot.palm_positions())},
                          velocity={"left": np.array([0.1, 0.0, 0.0]), "right": np.zeros(3)},
                          rotation={s: np.eye(3) for s in ("left", "right")})
    ctrl.step(q, qdot, robot.mass * 9.81, targets, 0.0)
    stack = ctrl.tasks
    for task in stack.tasks[:2]:
        rows = stack.rows[task.name]
        np.testing.assert_allclose(task.error(robot, targets), ctrl._error[rows], atol=1e-12)
        np.testing.assert_array_equal(task.jacobian(robot), robot.jacobian[rows])
        np.testing.assert_allclose(task.jacobian(robot) @ qdot - task.target_velocity(targets), ctrl._rate[rows],
                                   atol=1e-12)
    com = stack.tasks[2]
    np.testing.assert_allclose(com.error(robot, ctrl.com_desired), ctrl._error[stack.rows["com"]], atol=1e-12)
    assert np.linalg.norm(com.error(robot, ctrl.com_desired)) > 0  # a CoM reference off the CoM: not trivial
    posture = ctrl.posture_task
    np.testing.assert_allclose(posture.torque(q), posture.stiffness * (robot.home_pose() - q))
    assert set(TASK_CLASSES) == {"palm", "com", "orientation", "posture"}
    assert {type(t) for t in stack.tasks} | {type(posture)} <= set(TASK_CLASSES.values())


def test_the_palm_pair_writes_the_same_numbers_as_each_palm_task():
    """The model's two palm tasks written together (PalmPair, one batched product) and one by one
    (PalmTask.write) give the same error and rate rows, bit for bit, over random poses and targets."""
    from heavylift.core.control.whole_body import HandTargets
    from heavylift.core.tasks.palm import PalmPair
    from heavylift.core.tasks.stack import TaskReferences

    g = ControllerGains()
    tasks = [PalmTask(side, g.hand_stiffness, g.hand_damping) for side in ("left", "right")]
    robot = RobotModel()
    rng = np.random.default_rng(7)
    for _ in range(50):
        q = robot.home_pose() + rng.normal(0.0, 0.3, robot.num_joints)
        qdot = rng.normal(0.0, 0.5, robot.num_joints)
        robot.update(q, qdot)
        turn = [np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(2)]
        targets = HandTargets(position={s: rng.normal(0.0, 0.5, 3) for s in ("left", "right")},
                              velocity={s: rng.normal(0.0, 0.2, 3) for s in ("left", "right")},
                              rotation={"left": turn[0], "right": turn[1]})
        refs = TaskReferences(targets=targets)
        pair_err, pair_rate = np.zeros(12), robot.jacobian[:12] @ qdot
        PalmPair(pair_err, pair_rate).write(robot, refs)
        each_err, each_rate = np.zeros(12), robot.jacobian[:12] @ qdot
        for k, task in enumerate(tasks):
            task.write(robot, refs, each_err[6 * k:6 * k + 6], each_rate[6 * k:6 * k + 6])
        assert np.array_equal(pair_err, each_err) and np.array_equal(pair_rate, each_rate)
        assert np.linalg.norm(pair_err) > 0.1
