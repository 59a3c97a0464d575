"""The simulated robot behind :class:`heavylift.core.robot_interface.RobotInterface`: MuJoCo's plant with
its joint encoders, the base F/T sensor model (noise, bias, faults), the grippers, and what the log
records of the plant's ground truth (palms, plate, object, the floor's centre of pressure)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, NamedTuple

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.safety.faults import FaultInjector
from heavylift.core.control.friction import JointFriction, PlantFriction
from heavylift.exceptions import ConfigError
from heavylift.io.runlog import RunLog
from heavylift.sim.scene import Scene, finger_qpos_addresses

if TYPE_CHECKING:
    from heavylift.core.robot_interface import ImuReading
    from heavylift.sim.feet import AnkleFtSensors
    from heavylift.sim.imu import ImuSensor


class FtSensor:
    """The base F/T sensor as the controller sees it: the plant's reading plus noise and bias.

    :attr:`sequence` counts the samples delivered, as an F/T driver's packet counter does: a
    dropout (injected by ``faults``, :class:`heavylift.core.safety.faults.FaultInjector`) re-delivers the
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
        fresh = self._faults is None or self._faults.deliver_wrench(float(data.time), self.value)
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
    """The MuJoCo plant behind a :class:`~heavylift.core.robot_interface.RobotInterface`.

    The controller gets encoders and the F/T wrench from here; :meth:`observe` reads the plant's
    ground truth (palm sites, contacts, plate and object poses) for the log only. With a gripper
    model it is also a :class:`~heavylift.core.robot_interface.GripperInterface`; with ``friction``
    the joints' dry friction follows the Stribeck curve tick by tick.
    """

    def __init__(self, scene: Scene, data: mujoco.MjData, sensor: FtSensor | AnkleFtSensors,
                 friction: JointFriction | None = None, faults: FaultInjector | None = None,
                 imu: ImuSensor | None = None) -> None:
        self.scene = scene
        self.imu = imu
        self.faults = faults
        self.model = scene.model
        self.data = data
        self.sensor = sensor
        self.friction = PlantFriction(friction, scene.model, scene.dof_idx) if friction is not None else None
        self.gripper = GripperDrive(scene, data) if len(scene.gripper_actuators) else None
        self.control_period = float(scene.model.opt.timestep)
        # left, right; an index array (a list would be converted on every fancy index)
        self._palm_sites = np.asarray(scene.palm_sites, dtype=np.intp)
        self._pending_row: tuple[NDArray[np.float32], int] | None = None
        self._floor_rim = floor_rim_pairs(scene)

    def read_encoders(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        # take: the same copy as fancy indexing, without its index parsing (MjData's arrays persist)
        q, qdot = self.data.qpos.take(self.scene.qpos_idx), self.data.qvel.take(self.scene.dof_idx)
        if self.faults is not None:
            return self.faults.encoders(float(self.data.time), q, qdot)
        return q, qdot

    def read_wrench(self) -> NDArray[np.float64]:
        return self.sensor.read(self.data)

    def read_imu(self) -> ImuReading:
        """The pelvis IMU (:class:`heavylift.sim.imu.ImuSensor`; a plant built with one)."""
        if self.imu is None:
            raise ConfigError("this plant has no IMU model (SimulatedRobot(..., imu=ImuSensor(...)))")
        return self.imu.read(self.data)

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
            column[row] = floor_centre_of_pressure(self.data, self._floor_rim)
            self._pending_row = None
        mujoco.mj_step1(self.model, self.data)
        return float(self.data.time)

    def plate_tilt_deg(self) -> float:
        """Angle of the plate's normal from vertical [deg] (ground truth, for the log)."""
        return math.degrees(math.acos(max(-1.0, min(1.0, self.data.xmat[self.scene.plate_body, 8]))))

    def observe(self, log: RunLog, i: int) -> float:
        """Write the plant's ground truth into log row ``i``; returns the plate tilt [deg]."""
        data, cols, scene = self.data, log.data, self.scene
        cols["palm"][i] = data.site_xpos.take(self._palm_sites, axis=0)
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


class FloorRim(NamedTuple):
    """The floor-rim geom pairs as a flat table: ``table[geom1 * ngeom + geom2]`` is True for the
    floor against a plate rim geom (either order); ``codes`` = (ngeom, 1), so that the contacts'
    (geom1, geom2) rows times ``codes`` are their indices into ``table`` (one integer product)."""

    table: NDArray[np.bool_]
    codes: NDArray[np.int32]


def floor_rim_pairs(scene: Scene) -> FloorRim:
    """The floor-rim geom pairs of ``scene`` (:class:`FloorRim`)."""
    ngeom = scene.model.ngeom
    table = np.zeros((ngeom, ngeom), dtype=bool)
    table[scene.floor_geom, scene.rim_geoms] = True
    table[scene.rim_geoms, scene.floor_geom] = True
    return FloorRim(table.ravel(), np.array([ngeom, 1], dtype=np.int32))


def floor_centre_of_pressure(data: mujoco.MjData, floor_rim: FloorRim) -> tuple[float, float]:
    """Centre of pressure of the plate's floor contacts, from the solver's normal forces [m].

    ``floor_rim``: :func:`floor_rim_pairs` of the scene (one flat-table ``take`` for all
    contacts, faster than the 2-D fancy index it replaces: the same contacts are selected). The
    contact fields are strided views into MuJoCo's contact structs: the floor-rim contacts'
    indices are found once (one ``flatnonzero``) and each field is gathered with them, so the
    struct arrays are walked three times instead of six; the sum and the two dot products are
    the same calls on the same contiguous arrays as before (the same bits).
    """
    n = data.ncon
    if n == 0:
        return math.nan, math.nan
    contact = data.contact
    address = contact.efc_address[:n]
    # contacts inside the margin but not yet active have no constraint row (address -1)
    rows = np.flatnonzero(floor_rim.table.take(contact.geom[:n] @ floor_rim.codes) & (address >= 0))
    if not len(rows):
        return math.nan, math.nan
    # with elliptic cones the first constraint row of a contact carries its normal force
    normal = data.efc_force.take(address.take(rows))
    total = normal.sum()
    if total <= 0:
        return math.nan, math.nan
    pos = contact.pos.take(rows, axis=0)
    return float(normal @ pos[:, 0] / total), float(normal @ pos[:, 1] / total)


def settle_plant(scene: Scene, data: mujoco.MjData, q: NDArray[np.float64], seconds: float = 0.3,
                 powered: bool = False) -> None:
    """Let the plate (and object) come to rest on their contacts with the robot held at ``q``.

    MJCF places the plate exactly touching the floor, where soft contacts carry no load yet:
    without this the first ticks would be a short free fall that the F/T sensor would see.
    The robot's joints are held kinematically, as brakes would hold them before power-on.

    ``powered``: the joints also carry their gravity torques while held, and the first reading
    is taken so: the sensors start from the robot at rest instead of the instant its arms would
    start to fall (a robot on its own feet, whose ankle sensors see that as a 50 N horizontal
    jerk). The torques are a hold for the settling only: cleared before the first tick.
    """
    model = scene.model
    dofs = scene.dof_idx
    for _ in range(int(round(seconds / model.opt.timestep))):
        data.qpos[scene.qpos_idx] = q
        data.qvel[dofs] = 0.0
        if powered:
            data.qfrc_applied[dofs] = data.qfrc_bias[dofs]
        mujoco.mj_step(model, data)
    data.qpos[scene.qpos_idx] = q
    data.qvel[:] = 0.0
    data.time = 0.0
    mujoco.mj_forward(model, data)
    if powered:
        data.qfrc_applied[dofs] = data.qfrc_bias[dofs]
        mujoco.mj_forward(model, data)
        data.qfrc_applied[dofs] = 0.0
