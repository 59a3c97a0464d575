"""heavylift.core.tasks.stack: eq. 8's tasks stacked once, in the rows of the model's stacked Jacobian."""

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


def test_a_stack_out_of_the_jacobians_order_or_with_wrong_gains_is_refused():
    g = ControllerGains()
    with pytest.raises(ParameterError, match="stacked as"):
        TaskStack([PalmTask("right", g.hand_stiffness, g.hand_damping),
                   PalmTask("left", g.hand_stiffness, g.hand_damping), ComTask(g.com_stiffness, g.com_damping)])
    with pytest.raises(ParameterError, match="6 values"):
        TaskStack([PalmTask("left", (1.0,), g.hand_damping),
                   PalmTask("right", g.hand_stiffness, g.hand_damping), ComTask(g.com_stiffness, g.com_damping)])
