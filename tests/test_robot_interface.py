"""One control loop for every robot: the simulator and a replay driver give the same commands."""

import mujoco
import numpy as np

from heavylift.config import load_scenario
from heavylift.robot_interface import ReplayRobot, RobotInterface
from heavylift.scene import build_scene
from heavylift.simulation import FtSensor, SimulatedRobot, build_control_loop, run_scenario


def _short(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text("name: short\nsensor: {ft_noise_std: 1.0}\nestimator: {tare_s: 0.5}\ntasks:\n"
                    "  - {phase: settle, hold: 0.6}\n"
                    "  - {phase: approach, frame: object, left: [0, 0.2, 0], right: [0, -0.2, 0], move: 1.0}\n")
    return path


def test_simulated_and_replay_robots_implement_the_interface():
    scene = build_scene()
    data = mujoco.MjData(scene.model)
    assert isinstance(SimulatedRobot(scene, data, FtSensor(scene, 0.0, 0.0, np.random.default_rng(0))), RobotInterface)
    assert isinstance(ReplayRobot({"q": np.zeros((2, 19)), "qdot": np.zeros((2, 19)), "ft": np.zeros((2, 6))}),
                      RobotInterface)


def test_replaying_a_simulated_run_reproduces_its_torques(tmp_path):
    config = load_scenario(_short(tmp_path))
    recorded = run_scenario(config).log.arrays()
    replay = ReplayRobot(recorded, control_period=config["simulation"]["timestep"])
    loop = build_control_loop(config).loop  # the same construction and loop as the simulator's
    t = 0.0
    for _ in range(replay.ticks):
        loop.step(replay, t)
        t = replay.wait_for_next_tick()
    torques = np.array(replay.torques)
    assert torques.shape == recorded["tau"].shape
    assert np.array_equal(torques.astype(np.float32), recorded["tau"])
    # and the commands actually depend on the sensor stream: a biased F/T changes them
    biased = dict(recorded, ft=recorded["ft"] + np.array([0, 0, 50.0, 0, 0, 0]))
    loop2, replay2 = build_control_loop(config).loop, ReplayRobot(biased)
    t = 0.0
    for _ in range(replay2.ticks):
        loop2.step(replay2, t)
        t = replay2.wait_for_next_tick()
    assert not np.allclose(np.array(replay2.torques), torques)
