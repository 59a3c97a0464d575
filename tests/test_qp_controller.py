"""The QP whole-body controller (heavylift.core.control.qp.controller, heavylift.core.control.qp.problem), issue 18."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.core.control.whole_body import HandTargets, WholeBodyController
from heavylift.core.control.qp.controller import QpController
from heavylift.core.control.qp.problem import (ZmpRows, joint_acceleration_bounds, spring_scale, support_halfspaces,
                                       zmp_of_acceleration)
from heavylift.core.control.qp.solve import NO_BOUND, QpSolver
from heavylift.robots.support import SupportRegion
from heavylift.sim.runner import build_control_loop, run_scenario
from heavylift.core.estimation.zmp import zmp_from_wrench
from qp_reference import independent_dynamics, pickup_qp_controller


def support_polygon(radius: float, margin: float, sides: int) -> tuple[np.ndarray, np.ndarray]:
    """The plate disk of ``radius`` [m] shrunk by ``margin`` [m]: :func:`support_halfspaces` of a disk."""
    return support_halfspaces(SupportRegion("plate", radius, None, None), margin, sides)


SIDES = ("left", "right")


def _targets(ctrl: QpController, q: np.ndarray, offset: np.ndarray) -> HandTargets:
    robot = ctrl.robot
    robot.update(q, np.zeros_like(q))
    return HandTargets(position={s: robot.palm_position(s) + offset for s in SIDES},
                       velocity={s: np.zeros(3) for s in SIDES},
                       rotation={s: robot.palm_rotation(s).copy() for s in SIDES})


def test_unconstrained_equal_weights_match_numpy_least_squares() -> None:
    """No constraint active, every weight 1: τ = M·lstsq(A, b) + h, with A, b the stacked tasks."""
    ctrl = pickup_qp_controller(["controller.qp.palm_weight=1", "controller.qp.com_weight=[1,1,1]",
                        "controller.qp.posture_weight=1", "controller.qp.torque_weight=0",
                        "controller.qp.effort_weight=0"])
    rng = np.random.default_rng(3)
    q = ctrl.robot.home_pose() + rng.normal(0.0, 0.02, len(ctrl.robot.q))
    qdot = rng.normal(0.0, 0.05, len(q))
    targets = _targets(ctrl, q, np.array([0.003, -0.002, 0.004]))  # inside the 1 cm dead band: no spring
    fz = ctrl.robot.mass * 9.81
    for _ in range(3):  # reference chain started, J̇·q̇ by differences in place
        tau = ctrl.step(q, qdot, fz, targets, 0.0).copy()
    assert ctrl.last_solved
    assert np.allclose(ctrl.palm_force, 0.0)
    M, h = independent_dynamics(ctrl.robot, q, qdot)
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
    assert np.abs(tau - ctrl.fallback_torques()).max() > 0.1


def test_infeasible_constraints_fall_back_to_eq8_and_are_counted() -> None:
    """A ZMP region of 1 mm with the joints frozen (|q̈| ≈ 0) cannot hold the home pose's ZMP."""
    overrides = ["safety.balance.zmp_slow_margin_m=0.249", "safety.balance.zmp_pause_margin_m=0.249",
                 "controller.qp.joint_velocity=1e-6"]
    ctrl = pickup_qp_controller(overrides)
    config = load_scenario("pickup", overrides)
    eq8 = build_control_loop(config).loop.controller
    assert type(eq8) is WholeBodyController
    q = ctrl.robot.home_pose()
    qdot = np.zeros_like(q)
    targets = _targets(ctrl, q, np.zeros(3))
    fz = ctrl.robot.mass * 9.81
    ctrl._solve_relaxed = lambda: None  # the relaxed QP fails too: eq. 8's torques
    for _ in range(5):
        tau = ctrl.step(q, qdot, fz, targets, 0.0).copy()
        tau_eq8 = eq8.step(q, qdot, fz, targets, 0.0)
        assert not ctrl.last_solved
        assert np.array_equal(tau, tau_eq8)
    stats = ctrl.stats()
    assert stats["qp_solve_failures"] == 5 and len(stats["qp_failure_times_s"]) == 5
    assert stats["qp_relaxed_solves"] == 0
    assert stats["controller"] == "qp" and math.isfinite(stats["qp_solve_us"]["median"])


def test_an_infeasible_qp_is_solved_again_without_its_joint_rows_keeping_the_zmp_rows() -> None:
    """The same frozen joints and 1 mm ZMP region: without the q̈ bounds the QP moves the ZMP into
    the region (it keeps the ZMP and torque rows) and no eq. 8 tick is needed."""
    overrides = ["safety.balance.zmp_slow_margin_m=0.249", "safety.balance.zmp_pause_margin_m=0.249",
                 "controller.qp_joint_velocity=1e-6"]
    ctrl = pickup_qp_controller(overrides)
    q = ctrl.robot.home_pose()
    qdot = np.zeros_like(q)
    targets = _targets(ctrl, q, np.zeros(3))
    fz = ctrl.robot.mass * 9.81
    tau = ctrl.step(q, qdot, fz, targets, 0.0).copy()
    n = len(q)
    first = ctrl.solver.solve(ctrl.H, ctrl.f, ctrl.A, ctrl.lower, ctrl.upper)
    assert first is None  # the tick's own QP is infeasible
    assert ctrl.last_solved and ctrl.relaxed_solves == 1 and ctrl.solve_failures == 0
    rows = ctrl.A @ ctrl.qddot
    assert np.all(rows <= ctrl.upper[n:] + 1e-6) and np.all(rows >= ctrl.lower[n:] - 1e-6)  # ZMP, torques
    assert np.all(np.abs(tau) <= ctrl.robot.torque_limit + 1e-9)
    assert ctrl.stats()["qp_relaxed_solves"] == 1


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
def quick_lift() -> tuple[dict, object, dict[str, float]]:
    """pickup_quick cut after its quick lift (the load transfer), with the QP controller; and, of
    every solved tick, how far the QP's own command passed its torque, q̈ and (model) ZMP bounds."""
    # the QP's own ZMP constraint is under test, not the safety layer's measured-ZMP watch (which
    # would pause or abort the quick lift where the measured ZMP nears the edge)
    config = load_scenario("pickup_quick", ["controller.kind=qp", "safety.balance.zmp_watch=false"])
    config = config.with_changes(tasks=config.tasks[:4])
    worst = {"torque": -math.inf, "qddot": -math.inf, "zmp": -math.inf}
    step = QpController.step

    def checked(self: QpController, *args: object, **kwargs: object) -> np.ndarray:
        tau = step(self, *args, **kwargs)
        if self.last_solved:
            n = len(self.qddot)
            qp_tau = self.mass_matrix @ self.qddot + self.offset  # before saturation and friction
            worst["torque"] = max(worst["torque"], float(np.max(np.abs(qp_tau) - self.robot.torque_limit)))
            worst["qddot"] = max(worst["qddot"], float(np.max(np.maximum(self.lower[:n] - self.qddot,
                                                                          self.qddot - self.upper[:n]))))
            zmp = self.A[n:] @ self.qddot - self.upper[2 * n:]  # [N·m]: F_z·(n_kᵀp − r_k)
            worst["zmp"] = max(worst["zmp"], float(np.max(zmp)))
        return tau

    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(QpController, "step", checked)
        result = run_scenario(config)
    return config, result, worst


def test_closed_loop_quick_lift_keeps_zmp_torque_and_joint_limits(
        quick_lift: tuple[dict, object, dict[str, float]]) -> None:
    config, result, worst = quick_lift
    # the QP's commands, tick by tick: inside the torque limits and the q̈ bounds (joint range and
    # speed over the horizon), the model's ZMP inside the shrunk region (to the solver's tolerance)
    assert math.isfinite(worst["torque"]), "no tick solved"
    assert worst["torque"] <= 1e-4 and worst["qddot"] <= 1e-4 and worst["zmp"] <= 1e-3, worst
    log = result.log.arrays()
    stats = result.controller_stats
    assert not result.stopped_early
    assert float(log["object_pos"][-1, 2] - log["object_pos"][0, 2]) > 0.05  # lifted
    # torques: never past the limits; joints: never past their range
    parts = build_control_loop(config)
    robot = parts.robot_model
    assert np.all(np.abs(log["tau"]) <= robot.torque_limit + 1e-9)
    q = log["q"].astype(float)
    assert np.all(q >= robot.joint_range[:, 0] - 1e-3) and np.all(q <= robot.joint_range[:, 1] + 1e-3)
    # ZMP from the F/T wrench, on every tick the QP solved: inside the shrunk polygon up to the
    # stated approximation: the QP constrains the model's ZMP (linear momentum only, contact
    # forces as assumed); while the constraint binds in the load transfer the measured one
    # runs up to 2.3 cm past it on this lift, on ~4 % of the ticks (docs/qp.md)
    # one rule with the balance watch: the QP's margin is the watch's pause margin
    margin = config.safety.balance.zmp_pause_margin_m
    assert isinstance(parts.loop.controller, QpController) and parts.loop.controller.settings.zmp_margin == margin
    reach = config.plate.radius - margin
    failed = np.zeros(len(log["t"]), dtype=bool)
    failed[np.round(np.asarray(stats["qp_failure_times_s"]) / config.simulation.timestep).astype(int)] = True
    zmp = log["zmp_ft"].astype(float)
    ok = np.isfinite(zmp).all(axis=1) & ~failed
    assert ok.sum() > 0.9 * len(ok)
    distance = np.linalg.norm(zmp[ok], axis=1)
    assert np.max(distance) <= reach + 0.03
    assert np.mean(distance > reach) < 0.1
    assert stats["qp_solve_failures"] < 0.01 * len(log["t"])


def test_zmp_constraint_on_a_polygon_region_keeps_the_margin_to_every_edge() -> None:
    """A convex polygon (the soles' hull of a robot on its feet): the half-planes are its edges
    moved in by the margin, and a QP pushing the ZMP out stops it at that margin."""
    corners = np.array([[-0.08, -0.14], [0.16, -0.12], [0.18, 0.10], [-0.06, 0.15]])  # CCW, skewed
    region = SupportRegion("feet", None, corners, -0.9)
    margin = 0.02
    normals, offsets = support_halfspaces(region, margin, 32)
    assert len(offsets) == len(corners)
    rng = np.random.default_rng(5)
    points = rng.uniform(-0.2, 0.2, (4000, 2))
    admitted = np.all(points @ normals.T <= offsets, axis=1)
    margins = np.array([region.margin(p) for p in points])
    assert admitted.sum() > 100
    assert np.array_equal(admitted, margins >= margin)  # exactly the region shrunk by the margin
    # the QP: a CoM 0.6 m high asked to accelerate forward-left hard (its ZMP would leave the
    # polygon behind it, eq. 5); the constraint stops the ZMP on the shrunk boundary
    m, com = 40.0, np.array([0.02, 0.0, 0.6])
    palms, lift = np.array([[0.4, 0.15, 0.3], [0.4, -0.15, 0.3]]), np.array([30.0, 30.0])
    rows = ZmpRows(normals, offsets)
    G, b = rows.rows(m, com, np.eye(3), np.zeros(3), palms, lift)
    want = np.array([-4.0, -3.0, 0.0])
    assert region.margin(zmp_of_acceleration(m, com, want, palms, lift)) < 0  # unconstrained: outside
    solver = QpSolver("daqp", 3, len(b))
    lower = np.concatenate([np.full(3, -50.0), np.full(len(b), NO_BOUND)])
    upper = np.concatenate([np.full(3, 50.0), b])
    a = solver.solve(np.eye(3), -want, G, lower, upper)
    assert a is not None
    p = zmp_of_acceleration(m, com, a, palms, lift)
    assert region.margin(p) == pytest.approx(margin, abs=1e-6)  # held on the shrunk edge, not past it
    with pytest.raises(ValueError, match="no support region"):
        support_halfspaces(region, 0.2, 32)


def test_spring_scale_is_the_largest_share_the_torque_limits_allow() -> None:
    rng = np.random.default_rng(2)
    limit = np.full(7, 50.0)
    scratch = np.zeros(7)
    for _ in range(200):
        base = rng.uniform(-45.0, 45.0, 7)
        spring = rng.normal(0.0, 30.0, 7)
        alpha = spring_scale(base, spring, limit, scratch)
        assert 0.0 <= alpha <= 1.0
        assert np.all(np.abs(base + alpha * spring) <= limit + 1e-9)
        if alpha < 1.0:  # and no larger share fits
            assert np.any(np.abs(base + (alpha + 1e-6) * spring) > limit)


@pytest.mark.parametrize("angle", [0.02, 0.3])
def test_palm_orientation_error_beyond_the_dead_band_becomes_eq8_rotational_spring(angle: float) -> None:
    """A palm target turned by ``angle`` [rad]: inside θ_0 (0.05 rad) the acceleration task has all
    of the error and no moment is fed forward; beyond it the task keeps θ_0 along the same axis
    and the excess is eq. 8's K_tp,rot·(excess), restoring (same sense as the error)."""
    ctrl = pickup_qp_controller([])
    band = ctrl.settings.rotation_deadband
    q = ctrl.robot.home_pose()
    targets = _targets(ctrl, q, np.zeros(3))
    c, s = math.cos(angle), math.sin(angle)
    turn = np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    targets.rotation["left"] = turn @ targets.rotation["left"]
    fz = ctrl.robot.mass * 9.81
    for _ in range(2):
        ctrl.step(q, np.zeros_like(q), fz, targets, 0.0)
    left = ctrl.tasks.rotation_rows("left")
    full = ctrl._error[left]  # eq. 8's orientation error [rad]
    kept = ctrl._err[left]  # what the acceleration task tracks
    assert np.linalg.norm(full) == pytest.approx(math.sin(angle), rel=0.05)
    assert np.allclose(ctrl.palm_moment[1], 0.0)  # the right palm is on target
    if angle < band:
        assert np.allclose(ctrl.palm_moment[0], 0.0) and np.allclose(kept, full)
    else:
        assert np.linalg.norm(kept) == pytest.approx(band, rel=1e-9)
        assert np.allclose(np.cross(kept, full), 0.0, atol=1e-12)  # same axis
        stiffness = np.asarray(ctrl.gains.hand_stiffness[3:6])
        excess = full * (1.0 - band / np.linalg.norm(full))
        assert np.allclose(ctrl.palm_moment[0], stiffness * excess * ctrl.spring_scale)
        assert float(ctrl.palm_moment[0] @ full) > 0.0


def test_g1_pickup_with_the_trunk_posture_held_keeps_the_waist_off_its_stops() -> None:
    """G1's Table 1 pick-up with the QP (pickup_g1, its profile's ``qp.trunk_posture_factor``):
    the mapping's trunk joints stay well inside their range (G1's waist pitch and roll have only
    ±0.52 rad; with one posture weight for every joint the pitch sat on its stop from 16 s, the
    palms drifted apart and the box ended 60 mm off, docs/qp.md), the palms end symmetric and the
    box reaches its lift target."""
    from heavylift.analysis.metrics import summarize

    config = load_scenario("pickup_g1", ["controller.kind=qp"])
    assert config.controller.qp.trunk_posture_factor > 1  # the profile's, not the default
    result = run_scenario(config)
    summary = summarize(result)
    log = result.log.arrays()
    robot = build_control_loop(config).robot_model
    trunk = np.array([name in robot.layout.spec.trunk for name in robot.joint_names])
    q = log["q"].astype(float)[:, trunk]
    low, high = robot.joint_range[trunk].T
    assert np.min(np.minimum(q - low, high - q)) > 0.25  # [rad] from every stop, every tick
    off = np.linalg.norm(log["palm"][-1] - log["palm_target"][-1], axis=1)  # the squeeze, each side [m]
    assert abs(off[0] - off[1]) < 0.005
    assert summary["success"] and summary["object_target_error_m"] < 0.01
    assert summary["object_slip_m"] < 0.002 and summary["qp_solve_failures"] == 0


def test_the_grip_rule_sets_the_squeeze_the_qp_feeds_forward() -> None:
    """``grasp.squeeze: estimate`` with the QP (docs/grasp.md): palms blocked 4 cm short of targets
    past the box faces (beyond 2·d_0) press with the grip rule's force along their normals, not the
    springs' K·(excess); the difference (N − s)·b, b = J_lᵀ·n_l + J_rᵀ·n_r, is all that changes
    in the torque offset and the torque rows' bounds."""
    springs = pickup_qp_controller([])
    grip = pickup_qp_controller(["grasp.squeeze=estimate"])
    q = springs.robot.home_pose()
    fz = springs.robot.mass * 9.81
    for ctrl in (springs, grip):
        ctrl.robot.update(q, np.zeros_like(q))
        inward = {"left": np.array([0.0, -0.04, 0.0]), "right": np.array([0.0, 0.04, 0.0])}
        targets = HandTargets(position={s: ctrl.robot.palm_position(s) + inward[s] for s in SIDES},
                              velocity={s: np.zeros(3) for s in SIDES},
                              rotation={s: ctrl.robot.palm_rotation(s).copy() for s in SIDES})
        for _ in range(3):
            ctrl.step(q, np.zeros_like(q), fz, targets, 0.0)
    assert np.all(np.isnan(springs.squeeze))
    demand, capacity, applied = grip.squeeze
    assert applied == pytest.approx(min(demand, capacity))
    robot = grip.robot
    normals = np.einsum("kij,kj->ki", robot.palm_rotations(), grip._pad_normals)
    pressed = 0.5 * sum(float(grip.palm_force[i] @ normals[i]) for i in range(2))
    spring = 0.5 * sum(float(springs.palm_force[i] @ normals[i]) for i in range(2))
    assert pressed == pytest.approx(applied, rel=1e-9)
    assert abs(spring - applied) > 1.0  # the springs alone would squeeze otherwise
    jac = robot.jacobian
    rows = [grip.tasks.position_rows(s) for s in SIDES]
    unit = jac[rows[0]].T @ normals[0] + jac[rows[1]].T @ normals[1]
    assert np.allclose(grip.offset - springs.offset, (applied - spring) * unit, atol=1e-9)
    n = len(q)
    assert np.allclose(springs.upper[n:2 * n] - grip.upper[n:2 * n], (applied - spring) * unit, atol=1e-9)
