"""One control loop for every robot: the simulator and a replay driver give the same commands."""

import mujoco
import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.exceptions import HeavyliftError
from heavylift.core.robot_interface import ReplayRobot, RobotInterface
from heavylift.sim.scene import build_scene
from heavylift.sim.plant import FtSensor, SimulatedRobot
from heavylift.sim.runner import build_control_loop, run_scenario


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
    replay = ReplayRobot(recorded, control_period=config.simulation.timestep)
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


def _replay(config, recorded):
    """Run the scenario's own control loop against a ReplayRobot of ``recorded``."""
    replay = ReplayRobot(recorded, control_period=config.simulation.timestep)
    loop = build_control_loop(config).loop
    t = 0.0
    for _ in range(replay.ticks):
        loop.step(replay, t)
        t = replay.wait_for_next_tick()
    return replay


def test_the_experiment_loop_replays_with_friction_compensation_and_gripper_commands():
    """Table 2's set-up (gripper robot, plant friction, compensator): the replayed loop sends the
    same torques and the same gripper commands, at the same ticks, as it did in the simulator."""
    config = load_scenario("experiment", ["sensor.ft_noise_std=1.0"])
    config = config.with_changes(tasks=config.tasks[:2] + ({"phase": "grasp", "grip": "close", "hold": 0.3},
                                                           {"phase": "grasp", "grip": "open", "hold": 0.2}))
    assert config.friction.enabled and config.friction_compensation.enabled
    recorded = run_scenario(config).log.arrays()
    replay = _replay(config, recorded)
    assert np.array_equal(np.array(replay.torques).astype(np.float32), recorded["tau"])
    sent = recorded["grip"]
    changes = [0] + list(np.flatnonzero(np.diff(sent) != 0) + 1)
    assert replay.grips == [(int(i), bool(sent[i])) for i in changes]
    assert [closed for _, closed in replay.grips] == [False, True, False]
    # the compensator is in that loop: without it the same sensor stream gives other torques
    uncompensated = load_scenario("experiment", ["friction_compensation.enabled=false"])
    plain = _replay(uncompensated.with_changes(tasks=config.tasks), recorded)
    assert not np.allclose(np.array(plain.torques), np.array(replay.torques))


def test_a_robot_without_a_gripper_interface_is_refused_in_one_line():
    class NoGripper:  # a RobotInterface, but no write_grip
        control_period = 0.001

        def read_encoders(self):
            return np.zeros(19), np.zeros(19)

        def read_wrench(self):
            return np.array([0.0, 0.0, 52.0 * 9.81, 0.0, 0.0, 0.0])

        def write_torques(self, tau):
            pass

        def wait_for_next_tick(self):
            return 0.0

    config = load_scenario("experiment")
    config = config.with_changes(tasks=config.tasks[:1])  # the settle, which commands the grippers open
    robot = NoGripper()
    assert isinstance(robot, RobotInterface)
    with pytest.raises(HeavyliftError, match="NoGripper has no write_grip"):
        build_control_loop(config).loop.step(robot, 0.0)


def test_a_replayed_ft_dropout_trips_the_dropout_check_at_the_recorded_tick(tmp_path):
    """The log keeps the F/T sample counter; replayed, the safety layer sees the dropout as it did live."""
    config = load_scenario(_short(tmp_path))
    config = config.with_changes(faults=[{"sensor": "ft", "kind": "dropout", "start": 1.0, "duration": 0.1}])
    live = run_scenario(config)
    recorded = live.log.arrays()
    counter = recorded["ft_sequence"]
    # the counter stood still during the dropout, and only then
    assert np.count_nonzero(np.diff(counter) == 0) >= 90 and counter[-1] > 0
    live_faults = [(f.kind, f.tick) for f in live.safety.faults]
    assert live_faults and live_faults[0][0] == "ft_dropout"

    def replayed_faults(log):
        assembly = build_control_loop(config)
        replay = ReplayRobot(log, control_period=config.simulation.timestep)
        t = 0.0
        for _ in range(replay.ticks):
            assembly.loop.step(replay, t)
            t = replay.wait_for_next_tick()
        return [(f.kind, f.tick) for f in assembly.monitor.outcome.faults], replay

    faults, replay = replayed_faults(recorded)
    assert faults == live_faults
    assert np.array_equal(np.array(replay.torques).astype(np.float32), recorded["tau"])
    # without the counter the replay cannot tell a re-delivered sample from a new one
    no_counter = {k: v for k, v in recorded.items() if k != "ft_sequence"}
    assert ReplayRobot(no_counter).wrench_sequence is None
    assert "ft_dropout" not in [kind for kind, _ in replayed_faults(no_counter)[0]]
