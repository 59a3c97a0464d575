"""The compiled QP assembly (heavylift.core.qp_kernel) against the same QP built with NumPy from
heavylift.core.qp_problem's functions (the assembly as it was written before the kernel)."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.controller import GRAVITY, HandTargets
from heavylift.core.qp_controller import QpController
from heavylift.core.qp_problem import ZmpRows, joint_acceleration_bounds, spring_scale
from heavylift.core.qp_solve import NO_BOUND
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
    H = J.T @ (w[:, None] * J) + np.diag(w_post) + s.torque_weight * M.T @ M
    f = -(acc - bias) @ (w[:, None] * J) - w_post * post + s.torque_weight * M.T @ offset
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
    (0.05, 0.0, ["controller.qp_torque_weight=1e-4"]),  # springs that fit the torque limits, a torque cost
    (0.6, 0.0, ["controller.qp_load_feedforward=estimate"]),  # springs too strong: scaled down to the limits
    (0.004, 0.3, []),  # the left palm turned 0.3 rad: a rotational spring beyond θ_0 only
    (0.05, 0.0, ["controller.qp_trunk_posture_factor=50"]),  # the trunk's posture weighted 50× the arms'
    (0.05, 0.0, ["controller.qp_joint_deceleration=20"]),  # the braking rule for the joint ranges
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
