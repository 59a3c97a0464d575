"""Joint friction in the plant (static breakaway, Stribeck drop, viscous) and the compensator."""

import mujoco
import numpy as np
import pytest

from heavylift.cli.main import main
from heavylift.scenario.load import load_scenario
from heavylift.exceptions import ConfigError, ParameterError
from heavylift.core.control.friction import FrictionCompensator, FrictionSpec, PlantFriction
from heavylift.core.model import RobotModel
from kist19_names import JOINT_NAMES
from heavylift.core.model import robot_model_path
from heavylift.sim.scene import SceneSpec, build_scene
from heavylift.sim.factories import scene_spec
from heavylift.sim.plant import settle_plant

WAIST_PITCH = JOINT_NAMES.index("waist_pitch")
LEFT_ELBOW = JOINT_NAMES.index("left_elbow")


@pytest.fixture(scope="module")
def gripper_robot() -> RobotModel:
    return RobotModel(robot_model_path("robot_gripper"))


def _push(joint: int, fraction: float, seconds: float = 0.6) -> tuple[float, float]:
    """Hold the robot on exact gravity compensation, push one joint with ``fraction`` of its
    breakaway torque; returns (how far it turned [rad], the dry level at the end [N·m])."""
    friction = FrictionSpec().per_joint(RobotModel().torque_limit)
    scene = build_scene(SceneSpec(object=None, friction=friction))
    data = mujoco.MjData(scene.model)
    robot = RobotModel(base_height=scene.spec.plate.thickness)
    home = robot.home_pose()
    settle_plant(scene, data, home)
    plant = PlantFriction(friction, scene.model, scene.dof_idx)
    for _ in range(int(seconds / scene.model.opt.timestep)):
        q, qdot = data.qpos[scene.qpos_idx], data.qvel[scene.dof_idx]
        robot.update(q, qdot)
        tau = robot.gravity.copy()
        tau[joint] += fraction * friction.static[joint]
        data.ctrl[scene.actuator_idx] = tau
        plant.update(data)
        mujoco.mj_step(scene.model, data)
    turned = abs(float(data.qpos[scene.qpos_idx][joint] - home[joint]))
    return turned, float(scene.model.dof_frictionloss[scene.dof_idx[joint]])


def test_a_joint_pushed_below_breakaway_stays_put_and_above_it_slips():
    friction = FrictionSpec().per_joint(RobotModel().torque_limit)
    for joint in (WAIST_PITCH, LEFT_ELBOW):
        held, level_held = _push(joint, 0.8)
        slipped, level_slipping = _push(joint, 1.2)
        assert held < 1e-4, JOINT_NAMES[joint]  # a tenth of a milliradian in 0.6 s
        assert slipped > 100 * held and slipped > 0.01, JOINT_NAMES[joint]
        # at rest the level is the breakaway torque, once slipping it falls to the Coulomb level
        assert level_held == pytest.approx(friction.static[joint], rel=1e-3)
        assert level_slipping == pytest.approx(friction.coulomb[joint], rel=0.05)


def test_stribeck_curve_and_kinetic_torque():
    f = FrictionSpec(static_pct=3.0, coulomb_pct=2.0, viscous_pct=1.0, stribeck_velocity=0.02).per_joint(
        np.full(19, 100.0))
    assert np.allclose(f.level(np.zeros(19)), 3.0)
    assert np.allclose(f.level(np.full(19, 0.2)), 2.0, atol=1e-12)
    assert np.all(np.diff(f.level(np.linspace(0.0, 0.1, 19))) < 0)  # falls monotonically with speed
    assert np.allclose(f.kinetic_torque(np.full(19, -1.0)), 2.0 + 1.0)  # opposes motion


def test_friction_spec_rejects_a_kinetic_level_above_breakaway(tmp_path):
    with pytest.raises(ParameterError, match="coulomb_pct"):
        FrictionSpec(static_pct=1.0, coulomb_pct=2.0)
    path = tmp_path / "bad.yaml"
    path.write_text("friction: {enabled: true, static_pct: 1.0, coulomb_pct: 2.0}\n"
                    "tasks:\n  - {phase: settle, hold: 1.0}\n")
    with pytest.raises(ConfigError, match=r"bad.yaml: friction.coulomb_pct"):
        load_scenario(path)
    assert main(["run", str(path), "--quiet", "--out", str(tmp_path / "out")]) == 2
    assert not (tmp_path / "out").exists()


def test_friction_is_off_for_pickup_and_written_into_the_experiment_scene():
    pickup = scene_spec(load_scenario("pickup"))
    assert pickup.friction is None
    assert "frictionloss" not in build_scene(pickup).xml
    spec = scene_spec(load_scenario("experiment"))
    scene = build_scene(spec)
    assert np.allclose(scene.model.dof_frictionloss[scene.dof_idx], spec.friction.static)
    # the viscous part adds to the MJCF's own joint damping
    alone = build_scene(SceneSpec(object=None, robot_path=spec.robot_path))
    added = scene.model.dof_damping[scene.dof_idx] - alone.model.dof_damping[alone.dof_idx]
    assert np.allclose(added, spec.friction.viscous)


def test_compensator_follows_motion_when_slipping_and_the_push_when_stuck(gripper_robot):
    robot = gripper_robot
    friction = FrictionSpec().per_joint(robot.torque_limit)
    comp = FrictionCompensator(friction, scale=0.9, viscous=False)
    q = robot.home_pose()
    robot.update(q, np.zeros(19))
    rng = np.random.default_rng(1)
    push = rng.choice([-1.0, 1.0], 19) * friction.static  # a clear push on every joint
    stuck = comp.torque(np.zeros(19), robot.gravity + push, robot, 0.0).copy()
    assert np.allclose(stuck, 0.9 * friction.static * np.sign(push), rtol=1e-3)
    # the estimated object load is part of what the controller holds, not a push
    load = 20.0
    held_object = robot.gravity + load * (robot.palm_jacobian["left"][2] + robot.palm_jacobian["right"][2])
    assert np.allclose(comp.torque(np.zeros(19), held_object, robot, load), 0.0, atol=1e-9)
    moving = rng.choice([-1.0, 1.0], 19) * 0.2
    slipping = comp.torque(moving, robot.gravity - push, robot, 0.0)  # a push against the motion
    assert np.allclose(slipping, 0.9 * friction.coulomb * np.sign(moving), rtol=1e-3)
    # never more than the scaled breakaway, whatever it is fed: it cannot start a joint alone
    for _ in range(20):
        tau = comp.torque(rng.normal(0, 0.05, 19), rng.normal(0, 50, 19), robot, float(rng.uniform(0, 100)))
        assert np.all(np.abs(tau) <= 0.9 * friction.static + 1e-12)


def test_compensator_parameters_are_checked():
    friction = FrictionSpec().per_joint(np.full(19, 100.0))
    with pytest.raises(ParameterError, match="scale"):
        FrictionCompensator(friction, scale=1.5)
    with pytest.raises(ParameterError, match="velocity_band"):
        FrictionCompensator(friction, velocity_band=0.0)
