"""The closed loop: the MuJoCo plant, the sensors a real robot has, the controller at 1 kHz.

The controller is handed joint encoders and the base F/T wrench (with optional noise and bias)
and nothing else: never the object's mass, the contact forces or the plate's pose. Those are read
from the plant only to log ground truth beside what the controller believed.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.controller import ControllerGains, WholeBodyController
from heavylift.estimation import MassEstimator
from heavylift.exceptions import ConfigError
from heavylift.model import PALM_SITES, RobotModel
from heavylift.planning import ZPlanner, make_planner
from heavylift.loop import ControlLoop
from heavylift.runlog import RunLog
from heavylift.scene import ObjectSpec, PlateSpec, Scene, SceneSpec, build_scene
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
        robot_path=Path(config["robot"]["model"]) if config["robot"]["model"] else None,
    )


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
                      ramp=float(task["circle"].get("ramp", 0.0)) if circle is not None else 0.0)
        if moved and seg.move == 0:
            raise ConfigError(f"{config['source']}: tasks[{i}] sets new targets but move is 0 s")
        segments.append(seg)
        if circle is None:
            here = targets
        else:
            here = {side: TaskSequencer._circle_point(seg, side, 0.0)[0] for side in SIDES}
    return segments


def build_controller(config: dict[str, Any], robot: RobotModel) -> WholeBodyController:
    """The eq. 8 controller of a resolved scenario config."""
    p = config["planner"]
    dt = config["simulation"]["timestep"]
    kind = p["kind"]
    planner = None
    if kind == "bpb":
        planner = make_planner("bpb", u_x=p["u_x"], s_x=p["s_x"], k_x=p["k_x"])
    elif kind == "bp":
        planner = make_planner("bp", u_x=p["u_x"], p=p["p"], n=p["n"])
    elif kind == "fixed":
        planner = make_planner("fixed", x=p["x_fixed"])
    c = config["controller"]
    gains = ControllerGains(
        hand_stiffness=tuple(c["hand_stiffness"]), hand_damping=tuple(c["hand_damping"]),
        com_stiffness=tuple(c["com_stiffness"]), com_damping=tuple(c["com_damping"]),
        joint_damping=c["joint_damping"], posture_stiffness=c["posture_stiffness"],
    )
    estimator = MassEstimator(robot.mass, cutoff_hz=config["estimator"]["cutoff_hz"], dt=dt)
    return WholeBodyController(
        robot, planner, ZPlanner(u_z=p["u_z"], l_z=p["l_z"], s_z=p["s_z"], k_z=p["k_z"]), gains, estimator,
        smoothing_tau=p["tau"], mass_compensation=p["mass_compensation"] and kind in ("bpb", "bp"), dt=dt,
    )


@dataclass
class RunResult:
    config: dict[str, Any]
    log: RunLog
    scene: Scene
    phase_starts: list[tuple[float, str]]
    wall_time_s: float
    stopped_early: bool
    feedforward_start_s: float


class FtSensor:
    """The base F/T sensor as the controller sees it: the plant's reading plus noise and bias."""

    def __init__(self, scene: Scene, noise_std: float, bias_z: float, rng: np.random.Generator) -> None:
        self._force = scene.ft_force_adr
        self._torque = scene.ft_torque_adr
        self._noise = noise_std
        self._bias = np.array([0.0, 0.0, bias_z, 0.0, 0.0, 0.0])
        self._rng = rng
        self.value = np.zeros(6)

    def read(self, data: mujoco.MjData) -> NDArray[np.float64]:
        self.value[:3] = data.sensordata[self._force:self._force + 3]
        self.value[3:] = data.sensordata[self._torque:self._torque + 3]
        self.value += self._bias
        if self._noise > 0:
            self.value += self._rng.normal(0.0, self._noise, 6)
        return self.value


class SimulatedRobot:
    """The MuJoCo plant behind a :class:`~heavylift.robot_interface.RobotInterface`.

    The controller gets encoders and the F/T wrench from here; :meth:`observe` reads the plant's
    ground truth (palm sites, contacts, plate and object poses) for the log only.
    """

    def __init__(self, scene: Scene, data: mujoco.MjData, sensor: FtSensor) -> None:
        self.scene = scene
        self.model = scene.model
        self.data = data
        self.sensor = sensor
        self.control_period = float(scene.model.opt.timestep)
        self._palm_sites = [scene.model.site(PALM_SITES[s]).id for s in SIDES]
        self._is_rim = np.zeros(scene.model.ngeom, dtype=bool)
        self._is_rim[scene.rim_geoms] = True

    def read_encoders(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self.data.qpos[self.scene.qpos_idx], self.data.qvel[self.scene.dof_idx]

    def read_wrench(self) -> NDArray[np.float64]:
        return self.sensor.read(self.data)

    def write_torques(self, tau: NDArray[np.float64]) -> None:
        self.data.ctrl[self.scene.actuator_idx] = tau

    def wait_for_next_tick(self) -> float:
        mujoco.mj_step(self.model, self.data)
        return float(self.data.time)

    def plate_tilt_deg(self) -> float:
        """Angle of the plate's normal from vertical [deg] (ground truth, for the log)."""
        return math.degrees(math.acos(max(-1.0, min(1.0, self.data.xmat[self.scene.plate_body, 8]))))

    def observe(self, log: RunLog, i: int) -> float:
        """Write the plant's ground truth into log row ``i``; returns the plate tilt [deg]."""
        data, cols, scene = self.data, log.data, self.scene
        cols["palm"][i] = data.site_xpos[self._palm_sites]
        cols["zmp_contact"][i] = floor_centre_of_pressure(scene, data, self._is_rim)
        tilt = self.plate_tilt_deg()
        cols["plate_tilt"][i] = tilt
        cols["plate_pos"][i] = data.xpos[scene.plate_body]
        cols["plate_quat"][i] = data.xquat[scene.plate_body]
        if scene.object_body >= 0:
            cols["object_pos"][i] = data.xpos[scene.object_body]
            cols["object_quat"][i] = data.xquat[scene.object_body]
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


@dataclass
class Assembly:
    """Everything a scenario config builds besides the plant: the controller side of a run."""

    robot_model: RobotModel
    loop: ControlLoop
    sequencer: TaskSequencer
    home: NDArray[np.float64]


def build_control_loop(config: dict[str, Any], spec: SceneSpec | None = None) -> Assembly:
    """The controller, sequencer and control loop of a resolved scenario config.

    Used by the simulator and by every other :class:`~heavylift.robot_interface.RobotInterface`
    (a replayed log, a hardware driver): one construction, one code path.
    """
    spec = spec or scene_spec(config)
    dt = config["simulation"]["timestep"]
    robot_model = RobotModel(spec.robot_path, base_height=spec.plate.thickness,
                             mass_scale=(52.0 + config["robot"]["mass_error_kg"]) / 52.0)
    controller = build_controller(config, robot_model)
    home = robot_model.home_pose()
    robot_model.update(home, np.zeros(len(home)))
    start = {side: robot_model.palm_position(side).copy() for side in SIDES}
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
    return Assembly(robot_model, loop, sequencer, home)


def run_scenario(config: dict[str, Any], progress: bool = False) -> RunResult:
    """Simulate a resolved scenario config in closed loop and return its log."""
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
    robot = SimulatedRobot(scene, data, FtSensor(scene, config["sensor"]["ft_noise_std"],
                                                 config["sensor"]["ft_bias_z"], rng))
    steps = log.capacity
    stopped_early = False
    bar = None
    if progress:
        from tqdm import tqdm

        # counts tenths of simulated seconds; off automatically when stderr is not a terminal
        bar = tqdm(total=steps // 100, desc=config["name"], leave=False, disable=None, mininterval=0.25,
                   bar_format="{desc}: {percentage:3.0f}%|{bar}| {elapsed}<{remaining}")
    wall = time.perf_counter()
    for k in range(steps):
        i = loop.step(robot, k * dt)
        if robot.observe(log, i) > FALLEN_TILT_DEG:
            stopped_early = True
            break
        robot.wait_for_next_tick()
        if bar is not None and k % 100 == 99:
            bar.update(1)
    wall = time.perf_counter() - wall
    if bar is not None:
        bar.close()
    return RunResult(config, log, scene, sequencer.phase_starts(), wall, stopped_early, loop.feedforward_start_s)
