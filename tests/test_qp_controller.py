"""The QP whole-body controller (heavylift.core.qp_controller, heavylift.core.qp_problem), issue 18."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.core.controller import HandTargets, WholeBodyController
from heavylift.core.qp_controller import QpController
from heavylift.core.qp_problem import joint_acceleration_bounds, support_polygon, zmp_of_acceleration, ZmpRows
from heavylift.sim.runner import build_control_loop, run_scenario
from heavylift.core.zmp import zmp_from_wrench

SIDES = ("left", "right")


def _controller(overrides: list[str]) -> QpController:
    config = load_scenario("pickup", ["controller.kind=qp", *overrides])
    ctrl = build_control_loop(config).loop.controller
    assert isinstance(ctrl, QpController)
    return ctrl


def _targets(ctrl: QpController, q: np.ndarray, offset: np.ndarray) -> HandTargets:
    robot = ctrl.robot
    robot.update(q, np.zeros_like(q))
    return HandTargets(position={s: robot.palm_position(s) + offset for s in SIDES},
                       velocity={s: np.zeros(3) for s in SIDES},
                       rotation={s: robot.palm_rotation(s).copy() for s in SIDES})


def _independent_dynamics(ctrl: QpController, q: np.ndarray, qdot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M(q) and C(q,q̇)q̇ + g(q) in paper order from a fresh MjData (mj_forward: no shared state)."""
    model = ctrl.robot.model
    data = mujoco.MjData(model)
    qadr, dadr = ctrl.robot._qadr, ctrl.robot._dadr
    data.qpos[qadr] = q
    data.qvel[dadr] = qdot
    mujoco.mj_forward(model, data)
    full = np.zeros((model.nv, model.nv))
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, full, data.qM)
    else:
        mujoco.mj_fullM(model, data, full)
    return full[np.ix_(dadr, dadr)], data.qfrc_bias[dadr].copy()


def test_unconstrained_equal_weights_match_numpy_least_squares() -> None:
    """No constraint active, every weight 1: τ = M·lstsq(A, b) + h, with A, b the stacked tasks."""
    ctrl = _controller(["controller.qp_palm_weight=1", "controller.qp_com_weight=[1,1,1]",
                        "controller.qp_posture_weight=1", "controller.qp_torque_weight=0"])
    rng = np.random.default_rng(3)
    q = ctrl.robot.home_pose() + rng.normal(0.0, 0.02, len(ctrl.robot.q))
    qdot = rng.normal(0.0, 0.05, len(q))
    targets = _targets(ctrl, q, np.array([0.003, -0.002, 0.004]))  # inside the 1 cm dead band: no spring
    fz = ctrl.robot.mass * 9.81
    for _ in range(3):  # reference chain started, J̇·q̇ by differences in place
        tau = ctrl.step(q, qdot, fz, targets, 0.0).copy()
    assert ctrl.last_solved
    assert np.allclose(ctrl.palm_force, 0.0)
    M, h = _independent_dynamics(ctrl, q, qdot)
    J = ctrl.robot.jacobian
    A = np.vstack([J, np.eye(len(q))])
    b = np.concatenate([ctrl.task_acceleration - ctrl.task_bias, ctrl.posture_acceleration])
    qdd, *_ = np.linalg.lstsq(A, b, rcond=None)
    expected = M @ qdd + h
    # no constraint was active: torques inside their limits, q̈ inside its bounds, ZMP inside
    assert np.all(np.abs(expected) < ctrl.robot.torque_limit)
    lb, ub = joint_acceleration_bounds(q, qdot, ctrl.robot.joint_range, ctrl.settings.joint_velocity,
                                       ctrl.settings.horizon_s)
    assert np.all((qdd > lb) & (qdd < ub))
    assert np.linalg.norm(qdd) > 0.1  # the tasks ask for real motion, not a trivial zero
    assert np.allclose(tau, expected, rtol=1e-6, atol=1e-5), np.abs(tau - expected).max()
    # and it is not eq. 8: the QP is a different controller
    assert np.abs(tau - ctrl.tau_fallback).max() > 0.1


def test_infeasible_constraints_fall_back_to_eq8_and_are_counted() -> None:
    """A ZMP region of 1 mm with the joints frozen (|q̈| ≈ 0) cannot hold the home pose's ZMP."""
    overrides = ["controller.qp_zmp_margin=0.249", "controller.qp_joint_velocity=1e-6"]
    ctrl = _controller(overrides)
    config = load_scenario("pickup", overrides)
    eq8 = build_control_loop(config).loop.controller
    assert type(eq8) is WholeBodyController
    q = ctrl.robot.home_pose()
    qdot = np.zeros_like(q)
    targets = _targets(ctrl, q, np.zeros(3))
    fz = ctrl.robot.mass * 9.81
    for _ in range(5):
        tau = ctrl.step(q, qdot, fz, targets, 0.0).copy()
        tau_eq8 = eq8.step(q, qdot, fz, targets, 0.0)
        assert not ctrl.last_solved
        assert np.array_equal(tau, tau_eq8)
    stats = ctrl.stats()
    assert stats["qp_solve_failures"] == 5 and len(stats["qp_failure_times_s"]) == 5
    assert stats["controller"] == "qp" and math.isfinite(stats["qp_solve_us"]["median"])


def test_zmp_rows_agree_with_the_wrench_zmp() -> None:
    """The constraint's CoP equals zmp_from_wrench on the wrench the same motion needs."""
    rng = np.random.default_rng(0)
    m, com, acc = 52.0, np.array([0.1, 0.02, 0.6]), rng.normal(0, 1.0, 3)
    palms, lift = np.array([[0.6, 0.15, 0.2], [0.6, -0.15, 0.2]]), np.array([60.0, 40.0])
    g = np.array([0.0, 0.0, -9.81])
    force = m * acc - m * g + np.array([0, 0, lift.sum()])
    moment = np.cross(com, m * acc - m * g) + sum(np.cross(p, [0, 0, w]) for p, w in zip(palms, lift))
    h = 0.02  # carried to a sensor at height h
    moment_s = moment - np.cross([0, 0, h], force)
    assert np.allclose(zmp_of_acceleration(m, com, acc, palms, lift), zmp_from_wrench(force, moment_s, h))
    normals, offsets = support_polygon(0.25, 0.01, 16)
    G, b = ZmpRows(normals, offsets).rows(m, com, np.eye(3), np.zeros(3), palms, lift)
    p = zmp_of_acceleration(m, com, acc, palms, lift)
    assert np.allclose(G @ acc - b, (normals @ p - offsets) * force[2])


@pytest.fixture(scope="module")
def quick_lift() -> tuple[dict, object]:
    """pickup_quick cut after its quick lift (the load transfer), with the QP controller."""
    # the QP's own ZMP constraint is under test, not the safety layer's measured-ZMP watch (which
    # would pause or abort the quick lift where the measured ZMP nears the edge)
    config = load_scenario("pickup_quick", ["controller.kind=qp", "safety.balance.zmp_watch=false"])
    config = config.with_changes(tasks=config.tasks[:4])
    return config, run_scenario(config)


def test_closed_loop_quick_lift_keeps_zmp_torque_and_joint_limits(quick_lift: tuple[dict, object]) -> None:
    config, result = quick_lift
    log = result.log.arrays()
    stats = result.controller_stats
    c = config.controller
    assert not result.stopped_early
    assert float(log["object_pos"][-1, 2] - log["object_pos"][0, 2]) > 0.05  # lifted
    # torques: never past the limits; joints: never past their range
    robot = build_control_loop(config).robot_model
    assert np.all(np.abs(log["tau"]) <= robot.torque_limit + 1e-9)
    q = log["q"].astype(float)
    assert np.all(q >= robot.joint_range[:, 0] - 1e-3) and np.all(q <= robot.joint_range[:, 1] + 1e-3)
    # ZMP from the F/T wrench, on every tick the QP solved: inside the shrunk polygon up to the
    # stated approximation: the QP constrains the model's ZMP (linear momentum only, contact
    # forces as assumed); while the constraint binds in the load transfer the measured one
    # runs up to 2.3 cm past it on this lift (README, "The QP whole-body controller")
    reach = config.plate.radius - c["qp_zmp_margin"]
    failed = np.zeros(len(log["t"]), dtype=bool)
    failed[np.round(np.asarray(stats["qp_failure_times_s"]) / config.simulation.timestep).astype(int)] = True
    zmp = log["zmp_ft"].astype(float)
    ok = np.isfinite(zmp).all(axis=1) & ~failed
    assert ok.sum() > 0.9 * len(ok)
    assert np.max(np.linalg.norm(zmp[ok], axis=1)) <= reach + 0.025
    assert stats["qp_solve_failures"] < 0.01 * len(log["t"])
