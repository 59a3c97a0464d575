"""Using the load estimate: the lever rule, and eq. 4 / eq. 8 in the controller with a load held
off-centre (its wrench from MuJoCo's inverse dynamics of the robot with the load in its left palm)."""

import numpy as np
import pytest

from heavylift.core.control.whole_body import ControllerGains, HandTargets, WholeBodyController
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.estimation.load_use import LoadUse, lever_share, lever_shares
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import BpbPlanner, ZPlanner
from heavylift.core.planning.sequencer import FINGERS_FORWARD
from heavylift.exceptions import ParameterError
from test_load_estimation import LOAD_KG, _loaded_model, _Plant

G = 9.81


def test_lever_rule_balances_the_moment_about_the_load():
    left, right = np.array([0.6, 0.15]), np.array([0.6, -0.15])
    for y in (-0.1, 0.0, 0.08, 0.12):
        share = lever_share((0.6, y), left, right)
        # the shares' moments about the load's CoM cancel: λ·(p_L − c) + (1 − λ)·(p_R − c) = 0
        assert share * (left[1] - y) + (1 - share) * (right[1] - y) == pytest.approx(0.0, abs=1e-12)
    assert lever_share((0.6, 0.0), left, right) == 0.5
    assert lever_share((0.7, 0.0), left, right) == 0.5  # off the palm line: a moment, no share
    assert lever_share((0.6, 0.4), left, right) == 1.0  # beyond the left palm: all of it, clipped
    assert lever_share((0.6, float("nan")), left, right) == 0.5
    rows = lever_shares([(0.6, 0.08), (0.6, -0.3)], [left, left], [right, right])
    assert np.allclose(rows, [lever_share((0.6, 0.08), left, right), 0.0])


def _held(use: LoadUse):
    """A controller holding the 8 kg load (in its left palm) at the home pose, estimates converged."""
    robot = RobotModel()
    plant = _Plant(_loaded_model(offset=(0.0, 0.0, 0.0)))
    q = robot.home_pose()
    zero = np.zeros_like(q)
    ctrl = WholeBodyController(robot, BpbPlanner(), ZPlanner(), ControllerGains(posture_stiffness=0.0),
                               MassEstimator(robot.mass, 2.0, 1e-3), smoothing_tau=0.0, soft_start_s=1e-3,
                               load_estimator=LoadEstimator(robot), load_use=use)
    robot.update(q, zero)
    targets = HandTargets(position={s: robot.palm_position(s).copy() for s in ("left", "right")},
                          velocity={s: np.zeros(3) for s in ("left", "right")},
                          rotation={s: FINGERS_FORWARD for s in ("left", "right")})
    wrench = plant.wrench(q, zero, zero)
    truth = plant.load_com()
    for _ in range(3000):
        ctrl.step(q, zero, wrench[2], targets, 1.0, wrench=wrench)
    return ctrl, truth


def test_lever_split_loads_the_palm_nearer_the_load_and_y_task_leans_away():
    paper, _ = _held(LoadUse())
    used, truth = _held(LoadUse(load_com=True, y_compensation=True, lever_split=True))
    weight = paper.mass_estimate * G
    assert paper.mass_estimate == pytest.approx(LOAD_KG, rel=1e-3)
    # the paper: half and half; the lever rule: nearly all on the left palm, which holds the load
    spring_l, spring_r = paper.palm_force_z - 0.5 * weight
    assert used.palm_force_z[0] - spring_l == pytest.approx(weight, rel=0.02)
    assert used.palm_force_z[1] - spring_r == pytest.approx(0.0, abs=0.02 * weight)
    # eq. 4 in y: the robot's CoM leans right by m_obj·y_load/m_rob, the total CoM over the centre
    assert paper.com_desired[1] == 0.0
    lean = -LOAD_KG * truth[1] / used.robot.mass
    assert used.com_desired[1] == pytest.approx(lean, rel=0.01)
    assert used.load_com == pytest.approx(truth[:2], abs=1e-3)


def test_uses_without_an_estimator_are_refused():
    robot = RobotModel()
    with pytest.raises(ParameterError, match="load estimator"):
        WholeBodyController(robot, BpbPlanner(), ZPlanner(), ControllerGains(), MassEstimator(robot.mass),
                            smoothing_tau=0.0, load_use=LoadUse(lever_split=True))
