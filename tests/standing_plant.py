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


@dataclass
class Standing:
    layout: RobotLayout
    scene: Scene
    data: mujoco.MjData
    robot: SimulatedRobot
    base_qpos: int  #: the free joint's qpos address (truth, for the tests' comparisons only)
    base_dof: int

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
    rng = np.random.default_rng(seed)
    sensors = AnkleFtSensors(scene.model, layout.built, 0.0, 0.0, rng)
    robot = SimulatedRobot(scene, data, sensors, imu=ImuSensor(scene.model, noise, np.random.default_rng(seed + 1)))
    jid = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, BASE_FREE)
    out = Standing(layout, scene, data, robot, int(scene.model.jnt_qposadr[jid]), int(scene.model.jnt_dofadr[jid]))
    settle(out, layout.built.home, 0.3)
    data.time = 0.0
    return out


#: the stimulus driver's joint gains: [N·m/rad], [N·m·s/rad]
KP, KD = 2000.0, 60.0


def drive(s: Standing, reference: np.ndarray) -> None:
    """One tick of the plant-side stimulus: static hold plus joint PD to ``reference`` [rad]."""
    built = s.layout.built
    q, qd = s.data.qpos[s.scene.qpos_idx], s.data.qvel[s.scene.dof_idx]
    tau = static_hold_torques(s) + KP * (reference - q) - KD * qd
    s.robot.write_torques(np.clip(tau, -built.torque_limit, built.torque_limit))
    s.robot.wait_for_next_tick()


def settle(s: Standing, reference: np.ndarray, seconds: float) -> None:
    """Let the soles come to rest on the floor under the stimulus driver (the legs are joints: a
    kinematic hold as :func:`heavylift.sim.plant.settle_plant` does would let the base fall)."""
    for _ in range(int(round(seconds / s.scene.model.opt.timestep))):
        drive(s, reference)


def static_hold_torques(s: Standing) -> np.ndarray:
    """Plant-side stimulus: joint torques that carry the robot's gravity through both soles (least-norm
    contact wrenches at the sole bodies from the simulator's own bias forces and Jacobians)."""
    model, data = s.scene.model, s.data
    dofs = s.scene.dof_idx
    base = np.arange(s.base_dof, s.base_dof + 6)
    jac = []
    for sole in s.layout.built.soles:
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, sole.body)
        jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
        mujoco.mj_jacBody(model, data, jp, jr, bid)
        jac += [jp, jr]
    jc = np.vstack(jac)
    bias = data.qfrc_bias
    f = np.linalg.lstsq(jc[:, base].T, bias[base], rcond=None)[0]
    return bias[dofs] - jc[:, dofs].T @ f
