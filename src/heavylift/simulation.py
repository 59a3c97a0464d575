"""The closed loop: the MuJoCo plant, the sensors a real robot has, the controller at 1 kHz.

The controller is handed joint encoders and the base F/T wrench (with optional noise and bias)
and nothing else: never the object's mass, the contact forces or the plate's pose. Those are read
from the plant only to log ground truth beside what the controller believed.
"""

from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any, Callable, Iterator

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.controller import ControllerGains, WholeBodyController
from heavylift.estimation import MassEstimator
from heavylift.exceptions import ConfigError, ModelError
from heavylift.friction import FrictionCompensator, FrictionSpec, JointFriction, PlantFriction
from heavylift.model import PALM_SITES, RobotModel, actuator_indices, default_robot_path, load_mjcf
from heavylift.planning import ZPlanner, make_planner
from heavylift.loop import ControlLoop
from heavylift.faults import FaultInjector, resolve_faults
from heavylift.runlog import RunLog
from heavylift.safety import ABORTING, NORMAL, SafetyMonitor, SafetyOutcome, build_safety_monitor
from heavylift.scene import (ObjectSpec, PlateSpec, Scene, SceneSpec, build_scene, finger_qpos_addresses,
                             robot_model_path)
from heavylift.sequencer import SIDES, Segment, TaskSequencer

#: Tilt at which a run is stopped early: the robot has fallen, nothing more to learn [deg].
FALLEN_TILT_DEG = 30.0


def scene_spec(config: dict[str, Any]) -> SceneSpec:
    """The plant of a resolved scenario config."""
    obj = config["object"]
    plate = config["plate"]
    return SceneSpec(
        plate=PlateSpec(radius=plate["radius"], thickness=plate["thickness"], mass=plate["mass"],
                        rim_contacts=plate["rim_contacts"], friction=plate["friction"]),
        object=ObjectSpec(mass=obj["mass"], size=tuple(obj["size"]), x=obj["x"], y=obj["y"], z=obj["z"],
                          friction=obj["friction"]) if obj["present"] else None,
        robot_path=robot_model_path(config["robot"]["model"]),
        friction=plant_friction(config),
    )


def friction_spec(config: dict[str, Any]) -> FrictionSpec:
    """The scenario's ``friction`` section as a :class:`~heavylift.friction.FrictionSpec`."""
    f = config["friction"]
    return FrictionSpec(static_pct=f["static_pct"], coulomb_pct=f["coulomb_pct"], viscous_pct=f["viscous_pct"],
                        stribeck_velocity=f["stribeck_velocity"])


def plant_friction(config: dict[str, Any]) -> JointFriction | None:
    """The plant's joint friction (None when ``friction.enabled`` is false), from its torque limits."""
    if not config["friction"]["enabled"]:
        return None
    model = load_mjcf(robot_model_path(config["robot"]["model"]) or default_robot_path())
    return friction_spec(config).per_joint(np.abs(model.actuator_ctrlrange[actuator_indices(model)]).max(axis=1))


def friction_compensator(config: dict[str, Any], robot: RobotModel) -> FrictionCompensator | None:
    """The controller's friction compensator (None when ``friction_compensation.enabled`` is false).

    It uses the ``friction`` section as the identified model, enabled in the plant or not, so a
    compensator for friction the plant lacks can be studied too.
    """
    c = config["friction_compensation"]
    if not c["enabled"]:
        return None
    return FrictionCompensator(friction_spec(config).per_joint(robot.torque_limit), scale=c["scale"],
                               velocity_band=c["velocity_band"], torque_band=c["torque_band"], viscous=c["viscous"])


def build_segments(config: dict[str, Any], start: dict[str, NDArray[np.float64]]) -> list[Segment]:
    """Turn the scenario's task table into world-frame segments (object frame, 'raise' resolved)."""
    obj = config["object"]
    origin = np.array([obj["x"], obj["y"], obj["z"]])
    here = {side: np.asarray(start[side], dtype=float) for side in SIDES}
    segments = []
    for i, task in enumerate(config["tasks"]):
        targets: dict[str, Any] = {}
        for side in SIDES:
            if side in task:
                p = np.asarray(task[side], dtype=float)
                targets[side] = p + origin if task.get("frame", "world") == "object" else p
            else:
                targets[side] = here[side].copy()
            if "raise" in task:
                targets[side] = targets[side] + np.array([0.0, 0.0, task["raise"]])
        circle = None
        if "circle" in task:
            c = task["circle"]
            missing = {"x", "z", "diameter", "period", "turns", "y"} - set(c)
            if missing:
                raise ConfigError(f"{config['source']}: tasks[{i}].circle lacks {sorted(missing)[0]}")
            circle = (c["x"], c["z"], c["diameter"], c["period"], c["turns"], c["y"])
        moved = "left" in task or "right" in task or "raise" in task
        seg = Segment(phase=task["phase"], left=tuple(targets["left"]) if moved else None,
                      right=tuple(targets["right"]) if moved else None,
                      move=float(task.get("move", 0.0)), hold=float(task.get("hold", 0.0)), circle=circle,
                      ramp=float(task["circle"].get("ramp", 0.0)) if circle is not None else 0.0,
                      grip=task.get("grip"))
        if moved and seg.move == 0:
            raise ConfigError(f"{config['source']}: tasks[{i}] sets new targets but move is 0 s")
        segments.append(seg)
        if circle is None:
            here = targets
        else:
            here = {side: TaskSequencer._circle_point(seg, side, 0.0)[0] for side in SIDES}
    return segments


def planner_bound(config: dict[str, Any]) -> float:
    """u_x of eq. 1 [m]: ``planner.u_x`` if given, else the plate radius less ``planner.margin``."""
    p = config["planner"]
    return float(p["u_x"]) if p["u_x"] is not None else float(config["plate"]["radius"] - p["margin"])


def build_controller(config: dict[str, Any], robot: RobotModel) -> WholeBodyController:
    """The eq. 8 controller of a resolved scenario config."""
    p = config["planner"]
    dt = config["simulation"]["timestep"]
    kind = p["kind"]
    planner = None
    if kind == "bpb":
        planner = make_planner("bpb", u_x=planner_bound(config), s_x=p["s_x"], k_x=p["k_x"])
    elif kind == "bp":
        planner = make_planner("bp", u_x=planner_bound(config), p=p["p"], n=p["n"])
    elif kind == "fixed":
        planner = make_planner("fixed", x=p["x_fixed"])
    c = config["controller"]
    gains = ControllerGains(
        hand_stiffness=tuple(c["hand_stiffness"]), hand_damping=tuple(c["hand_damping"]),
        com_stiffness=tuple(c["com_stiffness"]), com_damping=tuple(c["com_damping"]),
        joint_damping=c["joint_damping"], posture_stiffness=c["posture_stiffness"],
    )
    estimator = MassEstimator(robot.mass, cutoff_hz=config["estimator"]["cutoff_hz"], dt=dt)
    args = (robot, planner, ZPlanner(u_z=p["u_z"], l_z=p["l_z"], s_z=p["s_z"], k_z=p["k_z"]), gains, estimator)
    kwargs: dict[str, Any] = dict(
        smoothing_tau=p["tau"], mass_compensation=p["mass_compensation"] and kind in ("bpb", "bp"), dt=dt,
        friction_compensator=friction_compensator(config, robot))
    if c.get("kind", "jt") == "qp":  # the constrained QP beside eq. 8 (heavylift.qp_controller)
        from heavylift.qp_controller import QpController, QpSettings

        return QpController(*args, support_radius=config["plate"]["radius"], settings=QpSettings.from_config(c),
                            **kwargs)
    return WholeBodyController(*args, **kwargs)


@dataclass
class RunResult:
    config: dict[str, Any]
    log: RunLog
    scene: Scene
    phase_starts: list[tuple[float, str]]
    wall_time_s: float
    stopped_early: bool
    feedforward_start_s: float
    #: what the safety layer saw and did (None with ``safety.enabled: false``)
    safety: SafetyOutcome | None = None
    #: the QP controller's solver keys (:meth:`heavylift.qp_controller.QpController.stats`); None for eq. 8
    controller_stats: dict[str, Any] | None = None


class FtSensor:
    """The base F/T sensor as the controller sees it: the plant's reading plus noise and bias.

    :attr:`sequence` counts the samples delivered, as an F/T driver's packet counter does: a
    dropout (injected by ``faults``, :class:`heavylift.faults.FaultInjector`) re-delivers the
    last sample and leaves it unchanged.
    """

    def __init__(self, scene: Scene, noise_std: float, bias_z: float, rng: np.random.Generator,
                 faults: FaultInjector | None = None) -> None:
        self._force = scene.ft_force_adr
        self._torque = scene.ft_torque_adr
        self._noise = noise_std
        self._bias = np.array([0.0, 0.0, bias_z, 0.0, 0.0, 0.0])
        self._rng = rng
        self._faults = faults
        self.value = np.zeros(6)
        self.sequence = 0

    def read(self, data: mujoco.MjData) -> NDArray[np.float64]:
        self.value[:3] = data.sensordata[self._force:self._force + 3]
        self.value[3:] = data.sensordata[self._torque:self._torque + 3]
        self.value += self._bias
        if self._noise > 0:
            self.value += self._rng.normal(0.0, self._noise, 6)
        fresh = True
        if self._faults is not None:
            delivered, fresh = self._faults.wrench(float(data.time), self.value)
            self.value[:] = delivered
        self.sequence += fresh
        return self.value


#: Finger speed of the simulated grippers [m/s]: fully open to closed (0.03 m) in 0.6 s.
GRIPPER_SPEED = 0.05


class GripperDrive:
    """The plant's grippers: the finger servos' targets slew at :data:`GRIPPER_SPEED` to the command."""

    def __init__(self, scene: Scene, data: mujoco.MjData) -> None:
        self._act = scene.gripper_actuators
        self._data = data
        ranges = scene.model.actuator_ctrlrange[self._act]
        self._open, self._closed = ranges[:, 0].copy(), ranges[:, 1].copy()
        self._target = self._open.copy()
        data.ctrl[self._act] = self._open
        self._finger_qpos = finger_qpos_addresses(scene.model)  # (left, right) x (upper, lower)

    def command(self, closed: bool) -> None:
        self._target = self._closed.copy() if closed else self._open.copy()

    def positions(self) -> NDArray[np.float64]:
        """Finger joint positions, (left, right) x (upper, lower) [m]: what a replay puts back."""
        return self._data.qpos[self._finger_qpos]

    def travel(self) -> NDArray[np.float64]:
        """Jaw travel from fully open of the left and right gripper (mean of the two fingers) [m]."""
        return self._data.qpos[self._finger_qpos].mean(axis=1)

    def advance(self, dt: float) -> None:
        """Move the servo targets one period ``dt`` [s] towards the command."""
        ctrl = self._data.ctrl[self._act]
        self._data.ctrl[self._act] = ctrl + np.clip(self._target - ctrl, -GRIPPER_SPEED * dt, GRIPPER_SPEED * dt)


class SimulatedRobot:
    """The MuJoCo plant behind a :class:`~heavylift.robot_interface.RobotInterface`.

    The controller gets encoders and the F/T wrench from here; :meth:`observe` reads the plant's
    ground truth (palm sites, contacts, plate and object poses) for the log only. With a gripper
    model it is also a :class:`~heavylift.robot_interface.GripperInterface`; with ``friction``
    the joints' dry friction follows the Stribeck curve tick by tick.
    """

    def __init__(self, scene: Scene, data: mujoco.MjData, sensor: FtSensor,
                 friction: JointFriction | None = None, faults: FaultInjector | None = None) -> None:
        self.scene = scene
        self.faults = faults
        self.model = scene.model
        self.data = data
        self.sensor = sensor
        self.friction = PlantFriction(friction, scene.model, scene.dof_idx) if friction is not None else None
        self.gripper = GripperDrive(scene, data) if len(scene.gripper_actuators) else None
        self.control_period = float(scene.model.opt.timestep)
        self._palm_sites = [scene.model.site(site).id for site in PALM_SITES.values()]  # left, right
        self._is_rim = np.zeros(scene.model.ngeom, dtype=bool)
        self._pending_row: tuple[NDArray[np.float32], int] | None = None
        self._is_rim[scene.rim_geoms] = True

    def read_encoders(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        q, qdot = self.data.qpos[self.scene.qpos_idx], self.data.qvel[self.scene.dof_idx]
        if self.faults is not None:
            return self.faults.encoders(float(self.data.time), q, qdot)
        return q, qdot

    def read_wrench(self) -> NDArray[np.float64]:
        return self.sensor.read(self.data)

    @property
    def wrench_sequence(self) -> int:
        """Samples the F/T sensor has delivered (unchanged while it drops out)."""
        return self.sensor.sequence

    def write_torques(self, tau: NDArray[np.float64]) -> None:
        self.data.ctrl[self.scene.actuator_idx] = tau

    def write_grip(self, closed: bool) -> None:
        if self.gripper is None:
            raise ConfigError("the task list commands the gripper, but the robot model has none "
                              "(set robot.model: robot_gripper)")
        self.gripper.command(closed)

    def wait_for_next_tick(self) -> float:
        if self.friction is not None:
            self.friction.update(self.data)
        if self.gripper is not None:
            self.gripper.advance(self.control_period)
        # mj_step split in two (bit-identical physics): finishing with mj_step1 leaves the body
        # poses computed at the new state, so the ground truth logged next tick matches its q.
        mujoco.mj_step2(self.model, self.data)
        if self._pending_row is not None:
            column, row = self._pending_row
            column[row] = floor_centre_of_pressure(self.scene, self.data, self._is_rim)
            self._pending_row = None
        mujoco.mj_step1(self.model, self.data)
        return float(self.data.time)

    def plate_tilt_deg(self) -> float:
        """Angle of the plate's normal from vertical [deg] (ground truth, for the log)."""
        return math.degrees(math.acos(max(-1.0, min(1.0, self.data.xmat[self.scene.plate_body, 8]))))

    def observe(self, log: RunLog, i: int) -> float:
        """Write the plant's ground truth into log row ``i``; returns the plate tilt [deg]."""
        data, cols, scene = self.data, log.data, self.scene
        cols["palm"][i] = data.site_xpos[self._palm_sites]
        # the contact forces of this state are solved in the next mj_step2: written there
        self._pending_row = (cols["zmp_contact"], i)
        tilt = self.plate_tilt_deg()
        cols["plate_tilt"][i] = tilt
        cols["plate_pos"][i] = data.xpos[scene.plate_body]
        cols["plate_quat"][i] = data.xquat[scene.plate_body]
        if scene.object_body >= 0:
            cols["object_pos"][i] = data.xpos[scene.object_body]
            cols["object_quat"][i] = data.xquat[scene.object_body]
        if self.gripper is not None:
            cols["finger_travel"][i] = self.gripper.travel()
            cols["finger_q"][i] = self.gripper.positions()
        return tilt


def floor_centre_of_pressure(scene: Scene, data: mujoco.MjData, is_rim: NDArray[np.bool_]) -> tuple[float, float]:
    """Centre of pressure of the plate's floor contacts, from the solver's normal forces [m]."""
    n = data.ncon
    if n == 0:
        return math.nan, math.nan
    contact = data.contact
    g1, g2 = contact.geom1[:n], contact.geom2[:n]
    mask = ((g1 == scene.floor_geom) & is_rim[g2]) | ((g2 == scene.floor_geom) & is_rim[g1])
    mask &= contact.efc_address[:n] >= 0  # contacts inside the margin but not yet active
    if not mask.any():
        return math.nan, math.nan
    # with elliptic cones the first constraint row of a contact carries its normal force
    normal = data.efc_force[contact.efc_address[:n][mask]]
    total = normal.sum()
    if total <= 0:
        return math.nan, math.nan
    pos = contact.pos[:n][mask]
    return float(normal @ pos[:, 0] / total), float(normal @ pos[:, 1] / total)


def settle_plant(scene: Scene, data: mujoco.MjData, q: NDArray[np.float64], seconds: float = 0.3) -> None:
    """Let the plate (and object) come to rest on their contacts with the robot held at ``q``.

    MJCF places the plate exactly touching the floor, where soft contacts carry no load yet:
    without this the first ticks would be a short free fall that the F/T sensor would see.
    The robot's joints are held kinematically, as brakes would hold them before power-on.
    """
    model = scene.model
    for _ in range(int(round(seconds / model.opt.timestep))):
        data.qpos[scene.qpos_idx] = q
        data.qvel[scene.dof_idx] = 0.0
        mujoco.mj_step(model, data)
    data.qpos[scene.qpos_idx] = q
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)


@contextmanager
def naming_the_model(config: dict[str, Any]) -> Iterator[None]:
    """Make a model error that does not say which file it is about name the scenario's robot.model."""
    try:
        yield
    except ModelError as err:
        path = config["robot"]["model"]
        if path and path in str(err):
            raise
        raise ModelError(f"{config['source']}: robot.model ({path or 'the shipped robot'}): {err}") from None


@dataclass
class Assembly:
    """Everything a scenario config builds besides the plant: the controller side of a run."""

    robot_model: RobotModel
    loop: ControlLoop
    sequencer: TaskSequencer
    home: NDArray[np.float64]
    monitor: SafetyMonitor | None = None


def build_control_loop(config: dict[str, Any], spec: SceneSpec | None = None) -> Assembly:
    """The controller, sequencer and control loop of a resolved scenario config.

    Used by the simulator and by every other :class:`~heavylift.robot_interface.RobotInterface`
    (a replayed log, a hardware driver): one construction, one code path.
    """
    with naming_the_model(config):
        spec = spec or scene_spec(config)
        robot_model = RobotModel(spec.robot_path, base_height=spec.plate.thickness,
                                 mass_scale=(52.0 + config["robot"]["mass_error_kg"]) / 52.0)
    dt = config["simulation"]["timestep"]
    controller = build_controller(config, robot_model)
    home = robot_model.home_pose()
    robot_model.update(home, np.zeros(len(home)))
    start: dict[str, NDArray[np.float64]] = {side: robot_model.palm_position(side).copy() for side in PALM_SITES}
    sequencer = TaskSequencer(build_segments(config, start), start)
    first = sequencer.segments[0]
    if first.move > 0 or first.circle is not None or first.hold < config["estimator"]["tare_s"] - 1e-9:
        raise ConfigError(f"{config['source']}: estimator.tare_s ({config['estimator']['tare_s']} s) must fit in "
                          f"the first task segment, a hold with nothing in the palms (tasks[0] holds {first.hold} s)")
    starts = [t for t, _ in sequencer.phase_starts()]
    ff_start = next((starts[i] for i, task in enumerate(config["tasks"]) if task.get("feedforward")), math.inf)
    steps = int(round(sequencer.duration / dt)) + 1
    log = RunLog(steps, list(dict.fromkeys(seg.phase for seg in sequencer.segments)))
    loop = ControlLoop(controller, sequencer, log, sensor_height=spec.plate.thickness,
                       tare_s=config["estimator"]["tare_s"], feedforward_start_s=ff_start,
                       feedforward_ramp_s=config["controller"]["feedforward_ramp_s"])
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


def run_scenario(config: dict[str, Any], progress: bool = False,
                 on_step: Callable[[mujoco.MjModel, mujoco.MjData], bool] | None = None) -> RunResult:
    """Simulate a resolved scenario config in closed loop and return its log.

    ``on_step(model, data)``, if given, is called after every physics step (e.g. to draw the
    plant in a viewer); the run ends early when it returns False.
    """
    with naming_the_model(config):
        spec = scene_spec(config)
        scene = build_scene(spec)
    model = scene.model
    dt = config["simulation"]["timestep"]
    model.opt.timestep = dt
    data = mujoco.MjData(model)
    parts = build_control_loop(config, spec)
    loop, log, sequencer = parts.loop, parts.loop.log, parts.sequencer
    settle_plant(scene, data, parts.home)
    rng = np.random.default_rng(config["seed"])
    injected = resolve_faults(config["faults"], config["seed"])
    faults = FaultInjector(injected) if injected else None
    robot = SimulatedRobot(scene, data, FtSensor(scene, config["sensor"]["ft_noise_std"],
                                                 config["sensor"]["ft_bias_z"], rng, faults=faults),
                           friction=spec.friction, faults=faults)
    monitor = parts.monitor
    plan_starts = sequencer.phase_starts()
    if any("grip" in task for task in config["tasks"]) and robot.gripper is None:
        raise ConfigError(f"{config['source']}: the tasks command a gripper (grip), but the robot model has none "
                          "(set robot.model: robot_gripper)")
    steps = log.capacity
    stopped_early = False
    bar = None
    if progress:
        from tqdm import tqdm

        # counts tenths of simulated seconds; off automatically when stderr is not a terminal
        bar = tqdm(total=steps // 100, desc=config["name"], leave=False, disable=None, mininterval=0.25,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
    wall = time.perf_counter()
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
        k += 1
    wall = time.perf_counter() - wall
    if bar is not None:
        bar.close()
    if monitor is not None and monitor.plan_lag:
        plan_starts = wall_clock_starts(plan_starts, log)
    stats = getattr(loop.controller, "stats", None)
    return RunResult(config, log, scene, plan_starts, wall, stopped_early, loop.feedforward_start_s,
                     safety=monitor.result(injected) if monitor is not None else None,
                     controller_stats=stats() if callable(stats) else None)
