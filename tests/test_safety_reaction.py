"""The robot's own reaction in the base F/T reading (heavylift.core.safety.reaction) and the F/T
step screen that takes it out before it calls a jump a bias."""

import copy
from pathlib import Path

import mujoco
import numpy as np
import pytest

import heavylift.scenario
from heavylift.analysis.metrics import summarize
from heavylift.core.model import RobotModel, actuated_indices
from kist19_names import JOINT_NAMES
from heavylift.core.safety.reaction import ReactionModel
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import run_scenario


def _base_force(robot: RobotModel, tau: np.ndarray) -> np.ndarray:
    """The force the world exerts on the fixed base [N] with joint torques ``tau``, at rest, from
    MuJoCo's own forward dynamics and RNE (independent of the formula under test). Joint
    friction (frictionloss, 1 N·m a joint in TALOS's URDF) is switched off: the formula is the
    frictionless one, and a friction-resisted step moves the base less than it predicts."""
    m = copy.copy(robot.model)
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    d = mujoco.MjData(m)
    d.qpos[:] = robot.data.qpos
    _, dadr = actuated_indices(m, robot.joint_names)
    d.qfrc_applied[dadr] = tau
    mujoco.mj_forward(m, d)
    mujoco.mj_rnePostConstraint(m, d)
    base = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, m.body(1).name)
    return np.array(d.cfrc_int[base][3:])


@pytest.mark.parametrize("joint", ["waist_pitch", "chest_pitch", "left_shoulder_pitch", "right_elbow"])
def test_the_predicted_force_step_is_the_momentum_rate_of_the_torque_step(joint):
    """ΔF = m·J_c·M⁻¹·Δτ against MuJoCo's base reaction for a 10 N·m step at one joint."""
    robot = RobotModel()
    q = robot.home_pose()
    robot.update(q, np.zeros_like(q))
    tau = robot.gravity.copy()
    step = np.zeros_like(q)
    step[JOINT_NAMES.index(joint)] = 10.0
    measured = _base_force(robot, tau + step) - _base_force(robot, tau)
    predicted = ReactionModel(robot).force_step(step)
    assert np.linalg.norm(measured) > 1.0  # a step the sensor feels
    assert np.allclose(predicted, measured, atol=0.02 * np.linalg.norm(measured))


@pytest.mark.parametrize("profile", ["g1", "talos"])
def test_the_force_step_of_another_robot_uses_its_own_joints(profile):
    """The same prediction on a mapped robot (its joints by its mapping, not the default robot's):
    a 5 N·m step at its first trunk joint and at its first left-arm joint."""
    from heavylift.core.model import layout_for

    robot = RobotModel(base_height=0.0, robot=layout_for(profile, ""))
    q = robot.home_pose()
    robot.update(q, np.zeros_like(q))
    spec = robot.layout.built.spec
    for joint in (spec.trunk[0], spec.arms["left"][0]):
        step = np.zeros_like(q)
        step[robot.joint_names.index(joint)] = 5.0
        measured = _base_force(robot, robot.gravity + step) - _base_force(robot, robot.gravity)
        predicted = ReactionModel(robot).force_step(step)
        assert np.linalg.norm(measured) > 0.1, joint
        assert np.allclose(predicted, measured, atol=0.02 * np.linalg.norm(measured)), joint


def _experiment_approach(tmp_path: Path) -> Path:
    """Table 2's scenario cut after its two approach moves (6.5 s): the grippers never touch the plate."""
    text = (Path(heavylift.scenario.__file__).parent / "scenarios" / "experiment.yaml").read_text()
    head, tasks = text.split("\ntasks:\n")
    kept = [line for line in tasks.splitlines() if line.strip().startswith("- {phase: settle")
            or line.strip().startswith("- {phase: approach")]
    assert len(kept) == 3
    path = tmp_path / "experiment_approach.yaml"
    path.write_text(head + "\ntasks:\n" + "\n".join(kept) + "\n")
    return path


def test_the_compensators_own_torque_step_while_approaching_is_no_ft_bias(tmp_path):
    """Friction off, compensator on: near 4.22 s chest_pitch's velocity changes sign, the compensator
    reverses its feed-forward (a −13 N·m step) and the base F_z steps by ≈ +42 N and holds. That is
    the robot's own reaction (the palms touch nothing), which the screen used to call ft_step; a real
    +80 N bias in the same approach is still one."""
    path = _experiment_approach(tmp_path)
    result = run_scenario(load_scenario(path, ["friction.enabled=false"]))
    s = summarize(result)
    log = result.log.arrays()
    ft = log["ft"]
    jumps = np.flatnonzero(np.abs(np.diff(ft[:, 2])) > 40.0)
    assert len(jumps) >= 1  # the sensor did jump by more than the screen's 40 N
    assert s["faults"] == [], s["faults"]
    path.write_text(path.read_text() + "faults:\n  - {sensor: ft, kind: bias, channel: fz, value: 80, start: 3.0}\n")
    biased = summarize(run_scenario(load_scenario(path, ["friction.enabled=false"])))
    assert [f["kind"] for f in biased["faults"]][:1] == ["ft_step"]
    assert 3.0 <= biased["faults"][0]["time_s"] <= 3.0 + 0.011


class _Sensor:
    """The F/T sample counter the screen reads (a fresh sample every tick)."""

    wrench_sequence = 0


def _screened_step(decelerate: bool) -> list[str]:
    """G1's F/T screen fed 80 ticks at rest on its home pose, its waist pitch turning at 0.34 rad/s;
    from tick 50 the base F_x steps by 45 N and stays. With ``decelerate`` the encoders show why: the
    waist decelerates (a stop) by exactly the Δq̈ that m·J_c·Δq̈ makes 45 N; without, they show a
    steady turn (a bias). Returns the fault kinds."""
    from heavylift.sim.runner import build_control_loop

    parts = build_control_loop(load_scenario("circle_g1"))
    monitor, robot = parts.monitor, parts.robot_model
    q = parts.home
    robot.update(q, np.zeros_like(q))
    trunk = [robot.joint_names.index(name) for name in robot.layout.built.spec.trunk]
    j = max(trunk, key=lambda i: abs(robot.com_jacobian[0, i]))  # the trunk's pitch
    lever = robot.mass * robot.com_jacobian[:, j]  # [N per rad/s²]
    assert abs(lever[0]) > 1.0  # it moves the CoM in x
    accel = 45.0 / lever[0]  # the Δq̈ whose reaction is +45 N in x [rad/s²]
    base = np.array([0.0, 0.0, robot.mass * 9.81, 0.0, 0.0, 0.0])
    sensor, dt = _Sensor(), monitor._dt
    qdot = np.zeros_like(q)
    qdot[j] = 0.34
    for k in range(80):
        wrench = base.copy()
        if k >= 50:
            wrench[:3] += lever * accel
            if decelerate:
                qdot[j] += accel * dt
        sensor.wrench_sequence = k
        monitor.screen(k, k * dt, sensor, q, qdot.copy(), wrench)
    return [f.kind for f in monitor.outcome.faults]


def test_a_step_the_encoders_accelerations_explain_is_no_ft_bias():
    """A joint running onto its stop (G1's waist pitch in circle_g1 with BP stepped F_x by 44 N in one
    tick, read as a bias before): the encoders saw the trunk decelerate, m·J_c·Δq̈ explains the step."""
    assert _screened_step(decelerate=True) == []


def test_the_same_step_with_the_joints_turning_steadily_is_an_ft_bias():
    assert _screened_step(decelerate=False) == ["ft_step"]


def test_the_force_of_an_acceleration_step_is_the_momentum_rate():
    """ΔF = m·J_c·Δq̈ equals the torque step's ΔF for the Δq̈ = M⁻¹·Δτ that step causes."""
    robot = RobotModel()
    q = robot.home_pose()
    robot.update(q, np.zeros_like(q))
    model = ReactionModel(robot)
    step = np.zeros_like(q)
    step[JOINT_NAMES.index("waist_pitch")] = 10.0
    m, d = robot.model, mujoco.MjData(robot.model)
    d.qpos[:] = robot.data.qpos
    mujoco.mj_forward(m, d)
    full = np.zeros((m.nv, m.nv))
    if hasattr(d, "qM"):
        mujoco.mj_fullM(m, full, d.qM)
    else:  # MuJoCo's newer signature mj_fullM(m, d, dst)
        mujoco.mj_fullM(m, d, full)
    _, dadr = actuated_indices(m, robot.joint_names)
    rhs = np.zeros(m.nv)
    rhs[dadr] = step
    qdd = np.linalg.solve(full, rhs)[dadr]
    assert np.allclose(model.force_of_acceleration(qdd), model.force_step(step), rtol=1e-9, atol=1e-9)
