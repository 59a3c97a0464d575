"""The compiled QP assembly (heavylift.core.control.qp.kernel) against the same QP built with NumPy from
heavylift.core.control.qp.problem's functions (the assembly as it was written before the kernel)."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.control.whole_body import GRAVITY, HandTargets
from heavylift.core.control.qp.controller import QpController
from heavylift.core.control.qp.problem import ZmpRows, joint_acceleration_bounds, spring_scale
from heavylift.core.control.qp.solve import NO_BOUND
from qp_reference import independent_dynamics, pickup_qp_controller

SIDES = ("left", "right")


def _numpy_assembly(ctrl: QpController, J_prev: np.ndarray, com_prev: np.ndarray, v_prev: np.ndarray,
                    targets: HandTargets, epsilon: float) -> dict[str, np.ndarray | float]:
    """The QP of this tick in NumPy, from the controller's state before its assembly ran."""
    s, robot, n = ctrl.settings, ctrl.robot, len(ctrl.robot.q)
    q, qdot, J = robot.q, robot.qdot, robot.jacobian
    M_dyn, h = independent_dynamics(ctrl.robot, q, qdot)
    stack = ctrl.tasks
    pos = [stack.position_rows(side) for side in SIDES]
    lin = np.r_[pos[0], pos[1]]
    com = stack.rows["com"]
    bias = (J - J_prev) @ qdot / ctrl.dt
    err, rate = ctrl._error.copy(), ctrl._rate.copy()
    force = np.zeros((2, 3))
    for i, rows in enumerate(pos):
        size = np.linalg.norm(err[rows])
        if size > s.squeeze_deadband:
            force[i] = err[rows] * (1.0 - s.squeeze_deadband / size)
            err[rows] -= force[i]
            force[i] *= ctrl.gains.hand_stiffness[:3]
    rot = [stack.rotation_rows(side) for side in SIDES]
    moment = np.zeros((2, 3))
    for i, rows in enumerate(rot):  # the orientation error beyond θ_0: eq. 8's rotational spring
        size = np.linalg.norm(err[rows])
        if size > s.rotation_deadband:
            moment[i] = err[rows] * (1.0 - s.rotation_deadband / size)
            err[rows] -= moment[i]
            moment[i] *= ctrl.gains.hand_stiffness[3:6]
    share = 1.0 if s.load_feedforward == "estimate" else epsilon
    lift = 0.5 * share * ctrl.mass_estimate * GRAVITY
    base = h + lift * (J[pos[0].start + 2] + J[pos[1].start + 2])
    spring = force.reshape(-1) @ J[lin] + moment.reshape(-1) @ J[np.r_[rot[0], rot[1]]]
    scale = spring_scale(base, spring, s.torque_headroom * robot.torque_limit, np.zeros(n))
    force = force * scale
    moment = moment * scale
    force[:, 2] += lift
    rate[com] -= (ctrl.com_desired - com_prev) / ctrl.dt
    kp, kd, w = ctrl._gains
    acc = kp * err - kd * rate
    for i, side in enumerate(SIDES):
        acc[pos[i]] += (targets.velocity[side] - v_prev[i]) / ctrl.dt
    if ctrl._tick <= ctrl._soft_start_ticks:  # eq. 8's CoM soft start (the first 0.5 s)
        x = (ctrl._tick - 1) / ctrl._soft_start_ticks
        acc[com] *= x * x * (3.0 - 2.0 * x)
    post = s.posture_kp * (ctrl.posture - q) - s.posture_kd * qdot
    held = 0.5 * share * ctrl.mass_estimate
    M = M_dyn + held * J[lin].T @ J[lin]
    offset = base + scale * spring + held * bias[lin] @ J[lin]
    trunk = np.array([name in robot.layout.spec.trunk for name in robot.joint_names])
    w_post = s.posture_weight * np.where(trunk, s.trunk_posture_factor, 1.0)
    d = s.torque_weight + s.effort_weight / robot.torque_limit ** 2  # ½·Σ d_j·τ_j², τ = M·q̈ + offset
    H = J.T @ (w[:, None] * J) + np.diag(w_post) + M.T @ (d[:, None] * M)
    f = -(acc - bias) @ (w[:, None] * J) - w_post * post + M.T @ (d * offset)
    load = np.full(2, 0.5 * ctrl.load_mass * GRAVITY)
    G, b = ZmpRows(ctrl.zmp.normals, ctrl.zmp.offsets).rows(robot.mass, robot.com, robot.com_jacobian, bias[com],
                                                             robot.palm_positions(), load)
    low, high = joint_acceleration_bounds(q, qdot, robot.joint_range, s.joint_velocity, s.horizon_s,
                                          s.joint_deceleration, ctrl.dt)
    return {"H": H, "f": f, "A": np.vstack([M, G]),
            "lower": np.r_[low, -robot.torque_limit - offset, np.full(len(b), NO_BOUND)],
            "upper": np.r_[high, robot.torque_limit - offset, b], "offset": offset, "scale": scale,
            "palm_force": force, "palm_moment": moment, "task_acceleration": acc, "task_bias": bias,
            "posture_acceleration": post}


@pytest.mark.parametrize("reach, turn, overrides", [
    (0.004, 0.0, []),  # inside the dead band: no spring
    (0.05, 0.0, ["controller.qp.torque_weight=1e-4"]),  # springs that fit the torque limits, a torque cost
    (0.05, 0.0, ["controller.qp.effort_weight=3"]),  # the effort Σ(τ_j/τ_max,j)²
    (0.05, 0.0, ["controller.qp.torque_weight=1e-4", "controller.qp.effort_weight=3"]),  # both torque terms
    (0.6, 0.0, ["controller.qp.load_feedforward=estimate"]),  # springs too strong: scaled down to the limits
    (0.004, 0.3, []),  # the left palm turned 0.3 rad: a rotational spring beyond θ_0 only
    (0.05, 0.0, ["controller.qp.trunk_posture_factor=50"]),  # the trunk's posture weighted 50× the arms'
    (0.05, 0.0, ["controller.qp.joint_deceleration=20"]),  # the braking rule for the joint ranges
])
def test_kernel_assembly_matches_numpy(reach: float, turn: float, overrides: list[str]) -> None:
    """Three ticks at moving states with a held estimate; the third's QP equals NumPy's to rounding."""
    ctrl = pickup_qp_controller(overrides)
    robot = ctrl.robot
    rng = np.random.default_rng(7)
    home = robot.home_pose()
    fz = robot.mass * GRAVITY + 8.0 * GRAVITY  # 8 kg on the palms
    states = [(home + rng.normal(0.0, 0.03, len(home)), rng.normal(0.0, 0.2, len(home))) for _ in range(3)]
    robot.update(*states[-1])  # the palm targets ``reach`` from where the last tick's palms are
    targets = HandTargets(position={s: robot.palm_position(s) + np.array([reach, -reach, reach]) for s in SIDES},
                          velocity={s: np.zeros(3) for s in SIDES},
                          rotation={s: robot.palm_rotation(s).copy() for s in SIDES})
    c, s_ = np.cos(turn), np.sin(turn)
    targets.rotation["left"] = np.array([[1.0, 0.0, 0.0], [0.0, c, -s_], [0.0, s_, c]]) @ targets.rotation["left"]
    for q, qdot in states:
        for side in SIDES:  # moving targets: their velocity differences enter the task accelerations
            targets.velocity[side] = rng.normal(0.0, 0.05, 3)
        J_prev, com_prev = robot.jacobian.copy(), ctrl.com_desired.copy()
        v_prev = ctrl._vel_prev.copy()
        ctrl.references(q, qdot, fz, targets, 0.7)
        ctrl.mass_estimate, ctrl.load_mass = 8.0, 7.5  # a held load, fed forward (the estimator lags)
        ctrl.assemble(targets, 0.7)
    expected = _numpy_assembly(ctrl, J_prev, com_prev, v_prev, targets, 0.7)
    scale = expected.pop("scale")
    assert ctrl.spring_scale == pytest.approx(scale, rel=1e-12)
    if reach > 0.5:
        assert 0.0 < scale < 1.0
    elif reach > 0.01:
        assert scale == 1.0 and np.abs(ctrl.palm_force[:, 0]).min() > 10.0  # a real squeeze
    else:
        assert np.allclose(ctrl.palm_force[:, :2], 0.0)
    if turn > ctrl.settings.rotation_deadband:
        assert np.abs(ctrl.palm_moment[0]).max() > 1.0  # the turned palm's rotational spring [N·m]
    else:
        assert np.allclose(ctrl.palm_moment, 0.0)
    for name, value in expected.items():
        got = getattr(ctrl, name)
        tol = 1e-9 * max(1.0, float(np.abs(value).max()))
        assert np.allclose(got, value, rtol=1e-9, atol=tol), (name, float(np.abs(got - value).max()))


def _held_controller(overrides: list[str]) -> QpController:
    """The pick-up's QP after three ticks at one state near the home pose (moving slowly), palms
    5 cm from their targets (springs that fit), 8 kg fed forward: the same QP for the same overrides."""
    ctrl = pickup_qp_controller(overrides)
    robot = ctrl.robot
    rng = np.random.default_rng(11)
    state = (robot.home_pose() + rng.normal(0.0, 0.03, robot.num_joints), rng.normal(0.0, 0.05, robot.num_joints))
    states = [state] * 3
    robot.update(*state)
    targets = HandTargets(position={s: robot.palm_position(s) + np.array([0.05, -0.05, 0.05]) for s in SIDES},
                          velocity={s: np.zeros(3) for s in SIDES},
                          rotation={s: robot.palm_rotation(s).copy() for s in SIDES})
    for q, qdot in states:
        ctrl.references(q, qdot, robot.mass * GRAVITY + 8.0 * GRAVITY, targets, 0.7)
        ctrl.mass_estimate, ctrl.load_mass = 8.0, 7.5
        ctrl.assemble(targets, 0.7)
    return ctrl


def _torques(ctrl: QpController, x: np.ndarray) -> np.ndarray:
    """τ(q̈ = x) [N·m] as the controller commands it, unsaturated (the kernel's qp_torques)."""
    n = len(x)
    tau, out = np.zeros(n), np.zeros(n)
    assert ctrl._qp_torques(ctrl._ws_data, ctrl._ws_index, x, -ctrl.robot.torque_limit, ctrl.robot.torque_limit,
                            tau, out, False)
    return tau


EFFORT = 30.0
NO_TORQUE_COST = ["controller.qp.effort_weight=0", "controller.qp.torque_weight=0"]


def test_effort_term_is_half_the_weighted_squared_torque_ratio() -> None:
    """The effort weight adds exactly ½·w_e·Σ_j (τ_j(q̈)/τ_max,j)² to the QP's cost, up to a
    constant, with τ(q̈) the torque the controller would command: checked at random q̈ [rad/s²]
    against the same state's QP without it (whose torque map M_eff, offset is the same)."""
    off = _held_controller(NO_TORQUE_COST)
    on = _held_controller(["controller.qp.torque_weight=0", f"controller.qp.effort_weight={EFFORT}"])
    assert np.array_equal(on.mass_matrix, off.mass_matrix) and np.array_equal(on.offset, off.offset)
    assert np.array_equal(on.A, off.A) and np.array_equal(on.upper, off.upper)  # constraints untouched
    limit = on.robot.torque_limit
    gaps = []
    for x in np.random.default_rng(3).normal(0.0, 20.0, (5, len(limit))):
        cost_on = 0.5 * x @ on.H @ x + on.f @ x
        cost_off = 0.5 * x @ off.H @ x + off.f @ x
        effort = 0.5 * EFFORT * float(np.sum((_torques(on, x) / limit) ** 2))
        gaps.append(cost_on - cost_off - effort)
    scale = 0.5 * EFFORT * float(np.sum((on.offset / limit) ** 2))  # the constant: ½·w_e·Σ(offset_j/τ_max,j)²
    assert scale > 1.0
    assert np.allclose(gaps, -scale, rtol=1e-9, atol=1e-9 * scale)


def test_effort_weight_lowers_the_solved_effort_within_the_constraints() -> None:
    """At one state, the QP solved with the effort weight on commands a smaller Σ(τ_j/τ_max,j)²
    than without it, its q̈ still inside the joint bounds, the torque limits and the ZMP rows,
    and it pays for it in task error (the trade the weight sets)."""
    efforts, task_costs = [], []
    for overrides in (NO_TORQUE_COST, ["controller.qp.torque_weight=0", f"controller.qp.effort_weight={EFFORT}"]):
        ctrl = _held_controller(overrides)
        x = ctrl.solver.solve(ctrl.H, ctrl.f, ctrl.A, ctrl.lower, ctrl.upper)
        assert x is not None
        n = len(x)
        rows = np.r_[x, ctrl.A @ x]
        slack = 1e-6 * (1.0 + np.abs(rows))
        assert np.all(rows >= ctrl.lower - slack) and np.all(rows <= ctrl.upper + slack)
        tau = _torques(ctrl, x)
        assert np.all(np.abs(tau) <= ctrl.robot.torque_limit * (1 + 1e-9) + 1e-6)
        efforts.append(float(np.sum((tau / ctrl.robot.torque_limit) ** 2)))
        w = ctrl._gains[2]
        residual = ctrl.robot.jacobian @ x + ctrl.task_bias - ctrl.task_acceleration
        task_costs.append(float(residual @ (w * residual)))
        assert n == ctrl.robot.num_joints
    assert efforts[1] < 0.99 * efforts[0]
    assert task_costs[1] > task_costs[0]
