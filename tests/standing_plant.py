"""Test helper: TALOS standing on its active legs in the plant (free base, soles on the floor, ankle
F/T sensors, the pelvis IMU), and a plant-side driver for stimuli (it reads the simulator's state;
never use it as a controller under test)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from heavylift.robots.layout import RobotLayout, standing_layout
from heavylift.sim.feet import BASE_FREE, AnkleFtSensors
from heavylift.sim.imu import NO_NOISE, ImuNoise, ImuSensor
from heavylift.sim.plant import SimulatedRobot
from heavylift.sim.scene import PlateSpec, Scene, SceneSpec, build_scene
from heavylift.sim.standing import LegHold


@dataclass
class Standing:
    layout: RobotLayout
    scene: Scene
    data: mujoco.MjData
    robot: SimulatedRobot
    base_qpos: int  #: the free joint's qpos address (truth, for the tests' comparisons only)
    base_dof: int
    hold: LegHold  #: the plant-side stimulus (heavylift.sim.standing)

    def truth(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """The simulator's base pos, quat, linear velocity (world) and angular velocity (body)."""
        a, d = self.base_qpos, self.base_dof
        return (self.data.qpos[a:a + 3].copy(), self.data.qpos[a + 3:a + 7].copy(),
                self.data.qvel[d:d + 3].copy(), self.data.qvel[d + 3:d + 6].copy())


def standing(name: str = "talos", noise: ImuNoise = NO_NOISE, seed: int = 0, friction: float = 1.0) -> Standing:
    layout = standing_layout(name)
    scene = build_scene(SceneSpec(plate=PlateSpec(friction=friction), object=None, robot=layout))
    data = mujoco.MjData(scene.model)
    data.qpos[scene.qpos_idx] = layout.built.home
    mujoco.mj_forward(scene.model, data)
    hold = LegHold(scene.model, layout.built, scene.qpos_idx, scene.dof_idx, scene.actuator_idx)
    hold.settle(data, layout.built.home, 0.3)
    rng = np.random.default_rng(seed)
    sensors = AnkleFtSensors(scene.model, layout.built, 0.0, 0.0, rng)
    robot = SimulatedRobot(scene, data, sensors, imu=ImuSensor(scene.model, noise, np.random.default_rng(seed + 1)))
    jid = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, BASE_FREE)
    return Standing(layout, scene, data, robot, int(scene.model.jnt_qposadr[jid]), int(scene.model.jnt_dofadr[jid]),
                    hold)


def drive(s: Standing, reference: np.ndarray) -> None:
    """One tick of the plant-side stimulus: the start-up hold (gravity through the soles, stiff PD)
    to ``reference`` [rad]."""
    s.robot.write_torques(s.hold.torques(s.data, reference))
    s.robot.wait_for_next_tick()
