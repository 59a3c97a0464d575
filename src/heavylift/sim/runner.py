"""The closed loop: the MuJoCo plant, the sensors a real robot has, the controller at 1 kHz.

The controller is handed joint encoders and the base F/T wrench (with optional noise and bias)
and nothing else: never the object's mass, the contact forces or the plate's pose. Those are read
from the plant only to log ground truth beside what the controller believed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.safety.faults import FaultInjector, resolve_faults
from heavylift.core.loop import ControlLoop
from heavylift.core.model import DEFAULT_SPEC, RobotModel
from heavylift.core.safety import ABORTING, NORMAL, SafetyMonitor, SafetyOutcome
from heavylift.core.planning.sequencer import TaskSequencer, palm_orientation
from heavylift.robots.layout import RobotLayout
from heavylift.robots.spec import SIDES
from heavylift.exceptions import ConfigError
from heavylift.io.runlog import RunLog
from heavylift.scenario.schema import Scenario
from heavylift.sim.factories import build_controller, build_safety_monitor, build_segments, naming_the_model, scene_spec
from heavylift.sim.feet import AnkleFtSensors
from heavylift.sim.plant import FtSensor, SimulatedRobot, settle_plant
from heavylift.sim.realtime import WallClockPacer
from heavylift.sim.scene import Scene, SceneSpec, build_scene

#: Tilt at which a run is stopped early: the robot has fallen, nothing more to learn [deg].
FALLEN_TILT_DEG = 30.0


@dataclass
class RunResult:
    config: Scenario
    log: RunLog
    scene: Scene
    phase_starts: list[tuple[float, str]]
    wall_time_s: float
    stopped_early: bool
    feedforward_start_s: float
    #: what the safety layer saw and did (None with ``safety.enabled: false``)
    safety: SafetyOutcome | None = None
    #: the controller's summary keys (:meth:`heavylift.core.control.protocol.Controller.stats`)
    controller_stats: dict[str, Any] | None = None
    #: wall time of each controller ``step`` call [µs], in tick order (issue 18's controller tick)
    controller_step_us: tuple[float, ...] = ()
    #: ``--realtime``: the paced loop's deadlines and tick latencies
    #: (:meth:`heavylift.sim.realtime.DeadlineStats.summary`); None when run as fast as possible
    realtime: dict[str, Any] | None = None

    @property
    def robot(self) -> RobotLayout:
        """The robot this run simulated and controlled: the one its scene was built from, resolved
        once from ``robot.spec`` (:func:`heavylift.sim.factories.robot_of`); what is read of a run
        afterwards (its summary, its figures) takes the robot from here, not from the name again."""
        return self.scene.spec.layout()


@dataclass
class Assembly:
    """Everything a scenario config builds besides the plant: the controller side of a run."""

    robot_model: RobotModel
    loop: ControlLoop
    sequencer: TaskSequencer
    home: NDArray[np.float64]
    monitor: SafetyMonitor | None = None


def build_control_loop(config: Scenario, spec: SceneSpec | None = None) -> Assembly:
    """The controller, sequencer and control loop of a resolved scenario.

    Used by the simulator and by every other :class:`~heavylift.core.robot_interface.RobotInterface`
    (a replayed log, a hardware driver): one construction, one code path.
    """
    with naming_the_model(config):
        spec = spec or scene_spec(config)
        layout = spec.layout()
        on_feet = layout.support.kind == "feet"  # on its own soles: no plate, the floor at z = 0
        robot_model = RobotModel(base_height=0.0 if on_feet else spec.plate.thickness,
                                 mass_error_kg=config.robot.mass_error_kg, robot=layout)
    dt = config.simulation.timestep
    controller = build_controller(config, robot_model)
    home = robot_model.home_pose()
    robot_model.update(home, np.zeros(len(home)))
    start: dict[str, NDArray[np.float64]] = {side: robot_model.palm_position(side).copy() for side in SIDES}
    layout = robot_model.layout
    rotation = {side: palm_orientation(side, layout.palm_finger[side], layout.palm_normal[side]) for side in SIDES}
    # a forearm hold's pads start far from the paper's orientation: turn to it along the approach
    turn = ({side: robot_model.palm_rotation(side).copy() for side in SIDES}
            if config.grasp.hold == "forearms" else None)
    sequencer = TaskSequencer(build_segments(config, start), start, rotation, turn)
    first = sequencer.segments[0]
    if first.move > 0 or first.circle is not None or first.hold < config.estimator.tare_s - 1e-9:
        raise ConfigError(f"{config.source}: estimator.tare_s ({config.estimator.tare_s} s) must fit in "
                          f"the first task segment, a hold with nothing in the palms (tasks[0] holds {first.hold} s)")
    starts = [t for t, _ in sequencer.phase_starts()]
    ff_start = next((starts[i] for i, task in enumerate(config.tasks) if task.feedforward), math.inf)
    steps = int(round(sequencer.duration / dt)) + 1
    log = RunLog(steps, list(dict.fromkeys(seg.phase for seg in sequencer.segments)), robot_model.num_joints)
    loop = ControlLoop(controller, sequencer, log, sensor_height=robot_model.base_height,
                       tare_s=config.estimator.tare_s, feedforward_start_s=ff_start,
                       feedforward_ramp_s=config.controller.feedforward_ramp_s)
    loop.supervisor = monitor = build_safety_monitor(config, controller, sequencer, loop.epsilon)
    return Assembly(robot_model, loop, sequencer, home, monitor)


def wall_clock_starts(plan_starts: list[tuple[float, str]], log: RunLog) -> list[tuple[float, str]]:
    """The plan's (start [s], phase) rows on the run's own clock: each segment starts at the first
    logged tick whose plan time reached its start (the balance guard slows the plan clock)."""
    t = log.data["t"][: log.size]
    plan = log.data["plan_time"][: log.size]
    out = []
    for start, phase in plan_starts:
        i = int(np.searchsorted(plan, start - 1e-9, side="left"))  # the plan clock never runs back
        out.append((float(t[i]) if i < len(t) else start + float(t[-1] - plan[-1]) if len(t) else start, phase))
    return out


def run_scenario(config: Scenario, progress: bool = False,
                 on_step: Callable[[mujoco.MjModel, mujoco.MjData], bool] | None = None,
                 realtime: bool = False) -> RunResult:
    """Simulate a resolved scenario in closed loop and return its log.

    ``on_step(model, data)``, if given, is called after every physics step (e.g. to draw the
    plant in a viewer); the run ends early when it returns False. ``realtime``: pace the loop to
    the wall clock at the control rate (:class:`heavylift.sim.realtime.WallClockPacer`) and
    report its missed deadlines and tick latencies in :attr:`RunResult.realtime`; the log is the
    same as without.
    """
    with naming_the_model(config):
        spec = scene_spec(config)
        scene = build_scene(spec)
    model = scene.model
    dt = config.simulation.timestep
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    parts = build_control_loop(config, spec)
    loop, log, sequencer = parts.loop, parts.loop.log, parts.sequencer
    settle_plant(scene, data, parts.home, powered=spec.layout().support.kind == "feet")
    rng = np.random.default_rng(config.seed)
    injected = resolve_faults(list(config.faults), config.seed, scene.spec.layout().joint_names)
    faults = FaultInjector(injected) if injected else None
    sensor = config.sensor
    layout = spec.layout()
    ft: FtSensor | AnkleFtSensors
    if layout.support.kind == "feet":  # one F/T per ankle, summed at the base (heavylift.sim.feet)
        assert layout.built is not None
        ft = AnkleFtSensors(model, layout.built, sensor.ft_noise_std, sensor.ft_bias_z, rng, faults=faults)
    else:
        ft = FtSensor(scene, sensor.ft_noise_std, sensor.ft_bias_z, rng, faults=faults)
    robot = SimulatedRobot(scene, data, ft, friction=spec.friction, faults=faults)
    monitor = parts.monitor
    plan_starts = sequencer.phase_starts()
    grips = [k for k, task in enumerate(config.tasks) if task.grip is not None]
    if grips and robot.gripper is None:
        raise ConfigError(f"{config.source}: tasks[{grips[0]}].grip commands a gripper, but the robot "
                          f"'{layout.name}' has none (a mapping names no grippers; the '{DEFAULT_SPEC}' variant "
                          "robot.model: robot_gripper has them)")
    steps = log.capacity
    stopped_early = False
    bar = None
    if progress:
        from tqdm import tqdm

        # counts tenths of simulated seconds; off automatically when stderr is not a terminal
        bar = tqdm(total=steps // 100, desc=config.name, leave=False, disable=None, mininterval=0.25,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
    pacer = WallClockPacer(dt) if realtime else None
    wall = time.perf_counter()
    if pacer is not None:
        pacer.start()
    k = 0
    while k < steps:
        i = loop.step(robot, k * dt)
        if robot.observe(log, i) > FALLEN_TILT_DEG:
            stopped_early = True
            break
        if monitor is not None:
            if monitor.mode != NORMAL and monitor.finished(k * dt):
                break
            lag = monitor.plan_lag
            if lag or monitor.mode == ABORTING:  # a slowed plan, or the way back, may outlast the plan
                need = int(round((sequencer.duration + lag) / dt)) + 1
                if need > steps:
                    steps = need
                    if steps > log.capacity:
                        log.reserve(steps + 1000)
        robot.wait_for_next_tick()
        if on_step is not None and not on_step(model, data):
            break
        if bar is not None and k % 100 == 99:
            bar.update(1)
        if pacer is not None:
            pacer.tick_done()
        k += 1
    loop.finish()  # the channels derived after the run are part of its wall time
    wall = time.perf_counter() - wall
    if bar is not None:
        bar.close()
    if monitor is not None and monitor.plan_lag:
        plan_starts = wall_clock_starts(plan_starts, log)
    return RunResult(config, log, scene, plan_starts, wall, stopped_early, loop.feedforward_start_s,
                     safety=monitor.result(injected) if monitor is not None else None,
                     controller_stats=loop.controller.stats(),
                     controller_step_us=tuple(loop.controller_step_us),
                     realtime=pacer.stats.summary() if pacer is not None else None)
