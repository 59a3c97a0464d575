"""The floating-base whole-body QP (:mod:`heavylift.core.control.qp.floating_base`): its solution
against MuJoCo's own dynamics, the soles carrying the weight, and TALOS on its active legs standing
still and squatting 10 cm in the plant with these torques, its base estimated from the IMU."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.core.control.qp.floating_base import GRAVITY, FloatingBaseQp, FloatingBaseTargets
from heavylift.core.estimation.base_pose import BasePoseEstimator
from heavylift.robots import build_robot, load_robot_spec
from heavylift.sim.scene import DEFAULT_ARMATURE
from standing_plant import standing

LOAD_KG = 6.0


@pytest.fixture(scope="module")
def qp():
    return FloatingBaseQp(build_robot(load_robot_spec("talos"), active_legs=True), armature=DEFAULT_ARMATURE)


def _standing_state(qp, rng=None, spread=0.0):
    """A state near half-sitting with the soles on the floor plane z = 0 (base height from the soles)."""
    built = qp.built
    q = built.home + (rng.normal(0, spread, built.dof) if rng is not None else 0.0)
    q = np.clip(q, built.joint_range[:, 0], built.joint_range[:, 1])
    quat = np.array([1.0, 0.0, 0.0, 0.0])
    if rng is not None:
        mujoco.mju_axisAngle2Quat(quat, np.array([0.0, 1.0, 0.0]), rng.normal(0, spread))
    qp.set_state(np.r_[0.0, 0.0, 0.0, quat], np.zeros(6), q, np.zeros(built.dof))
    points, _, _ = qp.sole_jacobians()
    height = -float(np.mean([p[2] for p in points]))
    return np.r_[0.0, 0.0, height, quat], q


def _targets(qp, **extra):
    d = qp.data
    return FloatingBaseTargets(com=d.subtree_com[qp.base_body].copy(), pelvis_quat=d.xquat[qp.base_body].copy(),
                               posture=qp.built.home.copy(), **extra)


def test_the_solution_satisfies_mujocos_dynamics_and_the_contact_limits(qp):
    rng = np.random.default_rng(7)
    base, q = _standing_state(qp, rng, spread=0.03)
    base_vel, qdot = rng.normal(0, 0.05, 6), rng.normal(0, 0.2, qp.built.dof)
    qp.set_state(base, base_vel, q, qdot)
    d = qp.data
    hands = {s: (d.site_xpos[qp.palm_sites[s]] + [0.03, 0.0, -0.02], np.array([1.0, 0.0, 0.0, 0.0]))
             for s in ("left", "right")}
    targets = _targets(qp, hands=hands, load_mass=LOAD_KG)
    targets.com = targets.com + [0.01, 0.0, -0.02]
    sol = qp.solve(targets)
    assert sol is not None
    # MuJoCo's own terms at the same state, on a data of its own
    m, data = qp.model, mujoco.MjData(qp.model)
    data.qpos[:7], data.qvel[:6] = base, base_vel
    data.qpos[qp.qpos_adr], data.qvel[qp.dof_adr] = q, qdot
    mujoco.mj_forward(m, data)
    mass = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, data, mass)
    generalized = np.zeros(m.nv)
    generalized[qp.dof_adr] = sol.tau
    for sole, body, wrench in zip(qp.soles, qp.sole_bodies, sol.wrenches, strict=True):
        point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ np.asarray(sole.pos)
        jp, jr, dp, dr = (np.zeros((3, m.nv)) for _ in range(4))
        mujoco.mj_jac(m, data, jp, jr, point, body)
        mujoco.mj_jacDot(m, data, dp, dr, point, body)
        generalized += jp.T @ wrench[:3] + jr.T @ wrench[3:]
        np.testing.assert_allclose(np.r_[jp @ sol.qacc + dp @ data.qvel, jr @ sol.qacc + dr @ data.qvel], 0.0,
                                   atol=1e-9)  # the soles do not accelerate
        # the sole's own frame: normal force, friction pyramid, CoP inside the rectangle
        rot = data.xmat[body].reshape(3, 3)
        force, moment = rot.T @ wrench[:3], rot.T @ wrench[3:]
        lim = qp.limits
        assert force[2] >= lim.min_normal - 1e-9
        assert abs(force[0]) <= lim.friction * force[2] + 1e-9 and abs(force[1]) <= lim.friction * force[2] + 1e-9
        assert abs(moment[0]) <= lim.cop_share * sole.size[1] / 2 * force[2] + 1e-9
        assert abs(moment[1]) <= lim.cop_share * sole.size[0] / 2 * force[2] + 1e-9
    for side in ("left", "right"):
        jp = np.zeros((3, m.nv))
        mujoco.mj_jacSite(m, data, jp, None, qp.palm_sites[side])
        generalized += jp.T @ np.array([0.0, 0.0, -LOAD_KG * GRAVITY / 2])  # the load pulls the hands down
    residual = mass @ sol.qacc + data.qfrc_bias - data.qfrc_passive - generalized
    assert np.abs(residual).max() < 1e-9
    assert np.all(np.abs(sol.tau) <= qp.built.torque_limit + 1e-9)


def test_a_joint_running_at_its_limit_is_braked_within_the_horizon(qp):
    base, q = _standing_state(qp)
    built = qp.built
    upper = built.joint_range[:, 1]
    elbow = built.joint_names.index(built.spec.arms["left"][3])
    q[elbow] = upper[elbow] - 0.01  # 10 mrad below its stop, running at it with 1 rad/s
    qdot = np.zeros(built.dof)
    qdot[elbow] = 1.0
    qp.set_state(base, np.zeros(6), q, qdot)
    sol = qp.solve(_targets(qp))
    assert sol is not None
    h = qp.limits.position_horizon
    coast = q + qdot * h + 0.5 * sol.qacc[qp.dof_adr] * h**2
    assert coast[elbow] <= upper[elbow] + 1e-9  # braked: it stops at the limit over the horizon
    assert q[elbow] + qdot[elbow] * h > upper[elbow]  # without the bound it would have run past
    assert sol.qacc[qp.dof_adr[elbow]] < -10.0
    assert np.all(coast <= upper + 1e-9) and np.all(coast >= built.joint_range[:, 0] - 1e-9)


def test_in_statics_the_soles_carry_the_robot_and_the_load(qp):
    base, q = _standing_state(qp)
    qp.set_state(base, np.zeros(6), q, np.zeros(qp.built.dof))
    sol = qp.solve(_targets(qp, load_mass=LOAD_KG))
    assert sol is not None
    total = sol.wrenches[:, :3].sum(axis=0)
    weight = (qp.mass + LOAD_KG) * GRAVITY
    # at rest with every target met the soles carry the robot and the load (the wrenches'
    # regularisation lets the CoM sag by a few mm/s²: a few tenths of a newton)
    assert total[2] == pytest.approx(weight, rel=1e-3)
    assert np.abs(total[:2]).max() < 1e-3 * weight
    # exactly: Newton's law for the CoM, Σ f = m·(c̈ + g) + the load's weight (q̇ = 0: c̈ = J_com·q̈)
    jcom = np.zeros((3, qp.nv))
    mujoco.mj_jacSubtreeCom(qp.model, qp.data, jcom, qp.base_body)
    expected = qp.mass * (jcom @ sol.qacc + [0.0, 0.0, GRAVITY]) + [0.0, 0.0, LOAD_KG * GRAVITY]
    np.testing.assert_allclose(total, expected, rtol=0, atol=1e-6)


def _run(seconds, com_offset):
    """TALOS on its legs driven by the QP's torques; the base from the IMU and the soles' kinematics."""
    s = standing()
    built = s.layout.built
    qp = FloatingBaseQp(built, armature=DEFAULT_ARMATURE)
    est = BasePoseEstimator(built)
    q, qdot = s.robot.read_encoders()
    state = est.update(q, qdot, s.robot.read_imu())
    qp.set_state(state.qpos(), state.qvel(), q, qdot)
    targets = _targets(qp)
    com0 = targets.com.copy()
    truth, failures = [], 0
    for i in range(int(round(seconds / 0.001))):
        q, qdot = s.robot.read_encoders()
        state = est.update(q, qdot, s.robot.read_imu())
        qp.set_state(state.qpos(), state.qvel(), q, qdot)
        targets.com = com0 + com_offset(i * 0.001)
        sol = qp.solve(targets)
        failures += sol is None
        if sol is not None:
            s.robot.write_torques(np.clip(sol.tau, -built.torque_limit, built.torque_limit))
        s.robot.wait_for_next_tick()
        mujoco.mj_comPos(s.scene.model, s.data)
        truth.append(s.data.subtree_com[s.scene.plate_body].copy())  # on feet the base is the 'plate' body
    return np.array(truth), failures


def test_standing_on_active_legs_holds_still_for_2_s():
    com, failures = _run(2.0, lambda t: np.zeros(3))
    assert failures == 0
    drift = np.abs(com - com[0]).max(axis=0)
    print(f"\nstanding 2 s: CoM drift max x, y, z {np.round(1000 * drift, 3)} mm")
    assert drift.max() < 5e-3


def test_a_10_cm_squat_and_back_up_tracks_the_com_height():
    depth = 0.10

    def down_and_up(t):  # down over 2 s, 0.5 s at the bottom, up over 2 s, 0.5 s standing
        phase = min(t / 2.0, 1.0) if t < 2.5 else max(1.0 - (t - 2.5) / 2.0, 0.0)
        return np.array([0.0, 0.0, -depth * 0.5 * (1 - np.cos(np.pi * phase))])

    com, failures = _run(5.0, down_and_up)
    assert failures == 0
    dz = com[:, 2] - com[0, 2]
    print(f"\nsquat: CoM z lowest {1000 * dz.min():.1f} mm (asked {-1000 * depth:.0f}), at 2.5 s "
          f"{1000 * dz[2499]:.1f} mm, at the end {1000 * dz[-1]:.2f} mm; x, y drift max "
          f"{np.round(1000 * np.abs(com[:, :2] - com[0, :2]).max(axis=0), 2)} mm")
    assert dz.min() < -0.9 * depth  # it went down
    assert abs(dz[-1]) < 5e-3  # and back up
    assert np.abs(com[:, :2] - com[0, :2]).max() < 5e-3  # over its soles throughout
