"""The QP's joint range bounds (heavylift.core.control.qp.problem.joint_acceleration_bounds, braking_limit;
the compiled twin in heavylift.core.control.qp.kernel): the horizon rule lets a joint arrive at its stop
with speed and overshoot it; the braking rule (``controller.qp.joint_deceleration`` D > 0,
viability as in Del Prete, RA-L 2018) stops it in range, decelerating at D at most."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.control.whole_body import GRAVITY, HandTargets
from heavylift.core.control.qp.kernel import braking_limit as kernel_braking_limit
from heavylift.core.control.qp.problem import braking_limit, joint_acceleration_bounds
from qp_reference import pickup_qp_controller

DT = 1e-3  # the control period [s]
RANGE = np.array([[-1.0, 1.0]])  # [rad]


def _driven_at_the_stop(deceleration: float, demand: float = 200.0, ticks: int = 3000) -> tuple[float, float]:
    """A double integrator from rest at q = 0 asking ``demand`` [rad/s²] toward its +1 rad stop,
    given the largest q̈ the bounds allow each tick (MuJoCo's semi-implicit Euler); returns the
    farthest it got [rad] and the strongest deceleration it was given [rad/s²]."""
    q, qdot = np.zeros(1), np.zeros(1)
    farthest, braking = 0.0, 0.0
    for _ in range(ticks):
        _, high = joint_acceleration_bounds(q, qdot, RANGE, 4.0, 0.1, deceleration, DT)
        acc = min(demand, float(high[0]))
        qdot = qdot + acc * DT
        q = q + qdot * DT
        farthest, braking = max(farthest, float(q[0])), min(braking, acc)
    return farthest, braking


@pytest.mark.parametrize("deceleration", [5.0, 20.0, 80.0])
def test_braking_rule_stops_a_joint_in_range_at_its_deceleration(deceleration: float) -> None:
    farthest, braking = _driven_at_the_stop(deceleration)
    assert 1.0 - 1e-3 < farthest < 1.0 + 1e-6  # it gets to the stop, and stays in range (Euler: < 1 µrad)
    assert braking >= -deceleration * 1.001  # never braked harder than D


def test_horizon_rule_overshoots_the_stop_and_brakes_at_twice_speed_over_horizon() -> None:
    """The rule the braking one replaces: arriving at 4 rad/s it passes the stop by > 1 cm·rad and
    brakes at ≈ 2·q̇/T, well beyond D = 20 rad/s²."""
    farthest, braking = _driven_at_the_stop(0.0)
    assert farthest > 1.01
    assert braking < -20.0


def test_numpy_and_compiled_braking_limits_agree() -> None:
    rng = np.random.default_rng(3)
    x, v = rng.uniform(-0.2, 1.0, 500), rng.uniform(-5.0, 5.0, 500)
    for d in (1.0, 20.0, 500.0):
        ref = braking_limit(x, v, d, DT, 0.1)
        got = np.array([kernel_braking_limit(float(a), float(b), d, DT, 0.1) for a, b in zip(x, v)])
        assert np.allclose(got, ref, rtol=1e-12, atol=1e-9)
    assert braking_limit(np.array([np.inf]), np.array([3.0]), 20.0, DT, 0.1)[0] == np.inf  # unlimited joint


def test_viable_states_keep_their_viability_after_the_tick() -> None:
    """From any state that can stop in range at D, the bound's q̈ leaves one that still can:
    (q̇ + a·dt)² ≤ 2D·(x − q̇·dt − ½a·dt²), the next state's distance to the stop positive."""
    rng = np.random.default_rng(5)
    d = 20.0
    x = rng.uniform(0.0, 1.0, 2000)
    v = rng.uniform(-1.0, 1.0, 2000) * np.sqrt(2.0 * d * x)  # viable: v² ≤ 2D·x
    a = braking_limit(x, v, d, DT, 0.1)
    v_next = v + a * DT
    x_next = x - v * DT - 0.5 * a * DT * DT
    assert np.all(x_next >= -1e-12)
    toward = v_next > 0
    assert np.all(v_next[toward] ** 2 <= 2.0 * d * x_next[toward] * (1 + 1e-9) + 1e-12)


@pytest.mark.parametrize("deceleration", [0.0, 20.0])
def test_qp_driving_joints_at_their_stops(deceleration: float) -> None:
    """The kist19 pick-up's QP with only its posture task, one joint per arm (the fourth, kist19's
    shoulder yaw) referenced 0.5 rad past its upper stop, the QP's q̈ integrated on its own model
    for 1.5 s: with the braking rule both end at their stops and no joint passes one; with the
    horizon rule some joint passes its stop."""
    ctrl = pickup_qp_controller([f"controller.qp.joint_deceleration={deceleration}", "controller.qp.palm_weight=0",
                                 "controller.qp.com_weight=[0,0,0]", "controller.qp.torque_weight=0",
                                 "controller.qp.effort_weight=0"])  # the posture task only, no torque cost
    robot = ctrl.robot
    q = robot.home_pose()
    qdot = np.zeros_like(q)
    robot.update(q, qdot)
    targets = HandTargets(position={s: robot.palm_position(s).copy() for s in ("left", "right")},
                          velocity={s: np.zeros(3) for s in ("left", "right")},
                          rotation={s: robot.palm_rotation(s).copy() for s in ("left", "right")})
    low, high = robot.joint_range[:, 0], robot.joint_range[:, 1]
    pushed = [robot.joint_names.index(arm[3]) for arm in robot.layout.spec.arms.values()]  # kist19: shoulder yaw
    ctrl.posture[pushed] = high[pushed] + 0.5
    worst = -np.inf  # the farthest any joint got past its range [rad] (negative: inside)
    for _ in range(1500):
        ctrl.step(q, qdot, robot.mass * GRAVITY, targets, 0.0)
        assert ctrl.last_solved
        qdot = qdot + ctrl.qddot * ctrl.dt
        q = q + qdot * ctrl.dt
        worst = max(worst, float(np.max(q - high)), float(np.max(low - q)))
    if deceleration > 0:
        assert worst < 1e-6  # none past its stop (Euler: < 1 µrad)
        assert np.all(high[pushed] - q[pushed] < 1e-3)  # both pushed joints at theirs
    else:
        assert worst > 1e-3
