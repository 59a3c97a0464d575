"""A robot on its own feet in the plant (``support.kind: feet``): free base, soles on the floor.

The compiled robot (:func:`heavylift.robots.build_robot`) has its base welded at the origin;
here the base gets a free joint instead and starts at the height that puts the soles on the
floor (world z = 0, world x, y = the base frame's at the start). Each sole is a thin box of the
mapping's size whose bottom face is the sole plane: the only robot geoms that touch the floor
(the floor and the soles share contact bit :data:`FLOOR_BIT`, which no other robot geom
has, so foot meshes never collide with it; an object that should land on the floor sets it too).
MuJoCo's box–plane contact puts a point at each touching corner, so the floor contacts' centre
of pressure is well defined while both soles are flat.

Ground truth for the log only (never for the controller): the floor contacts' centre of
pressure, and the soles' lift (:func:`sole_lift_mm`) from the base pose.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.safety.faults import FaultInjector
from heavylift.core.estimation.wrench_sum import FtArray
from heavylift.exceptions import ModelError
from heavylift.robots import BuiltRobot, FeetSupport

#: Thickness of the added sole boxes [m] (inside the foot, above the sole plane).
SOLE_THICKNESS = 0.01
#: Contact bit of the floor and the soles (robot geoms use bit 1).
FLOOR_BIT = 2
#: Name of the free joint given to the base.
BASE_FREE = "hl_base_free"
#: Name prefix of the added sole boxes (then the sole body's name).
SOLE_PREFIX = "hl_sole_"


@dataclass(frozen=True)
class FeetLayout:
    """Where the soles are: per sole, its four bottom corners in the base frame [m], (4, 3)."""

    sole_bodies: tuple[str, ...]
    corners: tuple[NDArray[np.float64], ...]
    base_height: float  #: height of the base origin above the floor at the start [m]


def feet_layout(robot: BuiltRobot) -> FeetLayout:
    """The soles' corners in the (fixed-base) model's base frame and the base's height [m]."""
    support = robot.spec.support
    if not isinstance(support, FeetSupport):
        raise ModelError(f"{robot.spec.source}: support: kind is not feet")
    model = robot.model
    data = mujoco.MjData(model)
    data.qpos[robot.qpos_adr] = robot.home
    mujoco.mj_kinematics(model, data)
    corners = []
    for sole in robot.soles:
        assert sole.size is not None and sole.pos is not None
        bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, sole.body)
        hx, hy = sole.size[0] / 2, sole.size[1] / 2
        local = np.array([[sx * hx, sy * hy, 0.0] for sx in (-1, 1) for sy in (-1, 1)]) + np.asarray(sole.pos)
        corners.append(data.xpos[bid] + local @ data.xmat[bid].reshape(3, 3).T)
    assert robot.support.floor_z is not None
    return FeetLayout(tuple(s.body for s in robot.soles), tuple(corners), -float(robot.support.floor_z))


def ankle_array(robot: BuiltRobot) -> FtArray:
    """The ankle sensors' frames in the base frame, from the model at its locked pose.

    What a real robot's F/T driver is calibrated with: legs locked, each sensor is rigid with the
    base, so its pose follows from the kinematics (never from the plant's state).
    """
    model = robot.model
    data = mujoco.MjData(model)
    data.qpos[robot.qpos_adr] = robot.home
    mujoco.mj_kinematics(model, data)
    sites = list(robot.ft_sites)
    return FtArray(data.site_xmat[sites].reshape(-1, 3, 3), data.site_xpos[sites])


class AnkleFtSensors:
    """The ankle F/T sensors as the controller sees them: summed into one wrench at the base.

    Each sensor reads MuJoCo's force/torque at its site, which is the wrench the leg exerts on the
    foot below it; the robot above feels the opposite, so each reading is negated (the plate's
    sensor, whose site body is the robot, needs no sign). Each gets its own noise (``noise_std``
    per channel) and F_z bias (``bias_z``), as separate sensors do, and the N readings are carried
    to the base origin (:class:`heavylift.core.estimation.wrench_sum.FtArray`): the result is what one sensor
    under the base would read, and everything downstream (the mass estimate, the F/T ZMP at the
    base's height) is the plate's. Injected faults act on the summed wrench (the driver's output).
    The same interface as :class:`heavylift.sim.plant.FtSensor` (``read``, ``value``, ``sequence``).
    """

    def __init__(self, model: mujoco.MjModel, robot: BuiltRobot, noise_std: float, bias_z: float,
                 rng: np.random.Generator, faults: FaultInjector | None = None) -> None:
        def adr(name: str) -> int:
            sid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, name)
            if sid < 0:
                raise ModelError(f"{robot.spec.source}: support.ft: the plant has no sensor '{name}'")
            return int(model.sensor_adr[sid])

        self._adr = [(adr(force), adr(torque)) for force, torque in robot.ft_sensors]
        self.array = ankle_array(robot)
        self._noise = noise_std
        self._bias = np.zeros((len(self._adr), 6))
        self._bias[:, 2] = bias_z
        self._rng = rng
        self._faults = faults
        self._raw = np.zeros((len(self._adr), 6))
        self.value = np.zeros(6)
        self.sequence = 0

    def read(self, data: mujoco.MjData) -> NDArray[np.float64]:
        raw = self._raw
        for i, (force, torque) in enumerate(self._adr):
            raw[i, :3] = data.sensordata[force:force + 3]
            raw[i, 3:] = data.sensordata[torque:torque + 3]
        np.negative(raw, out=raw)
        raw += self._bias
        if self._noise > 0:
            raw += self._rng.normal(0.0, self._noise, raw.shape)
        self.value[:] = self.array.combine(raw)
        fresh = self._faults is None or self._faults.deliver_wrench(float(data.time), self.value)
        self.sequence += fresh
        return self.value


def add_soles(mj: mujoco.MjSpec, robot: BuiltRobot, friction: float) -> None:
    """Add a sole box to each sole body of the robot's spec ``mj`` (its bottom face the sole plane)."""
    assert isinstance(robot.spec.support, FeetSupport)
    for sole in robot.soles:  # explicit, or from the sole body's collision geoms (build_robot)
        assert sole.size is not None and sole.pos is not None
        geom = mj.body(sole.body).add_geom(
            name=f"{SOLE_PREFIX}{sole.body}", type=mujoco.mjtGeom.mjGEOM_BOX,
            size=[sole.size[0] / 2, sole.size[1] / 2, SOLE_THICKNESS / 2],
            pos=[sole.pos[0], sole.pos[1], sole.pos[2] + SOLE_THICKNESS / 2],
            contype=FLOOR_BIT, conaffinity=FLOOR_BIT, rgba=[0.25, 0.25, 0.3, 1.0])
        geom.condim = 3
        geom.friction = [friction, 0.005, 0.0001]


def attach_on_feet(scene: mujoco.MjSpec, robot_spec: mujoco.MjSpec, robot: BuiltRobot, friction: float) -> None:
    """Stand the compiled robot on the floor of a plant built for a plate (:mod:`heavylift.sim.scene`).

    The plate goes; the floor keeps only :data:`FLOOR_BIT`, which the soles, the object and its
    stand have too (the robot's other geoms never touch the floor); the base, free, starts at the
    height that puts the soles on the floor (world x, y = base frame x, y).
    """
    scene.delete(scene.body("plate"))
    for geom in scene.geoms:
        if geom.name == "floor":
            geom.contype, geom.conaffinity = FLOOR_BIT, FLOOR_BIT
            geom.friction = [friction, 0.005, 0.0001]
        else:  # the object and its stand: they touch the robot (bit 1) and may land on the floor
            geom.contype, geom.conaffinity = geom.contype | FLOOR_BIT, geom.conaffinity | FLOOR_BIT
    add_soles(robot_spec, robot, friction)
    frame = scene.worldbody.add_frame(pos=[0.0, 0.0, feet_layout(robot).base_height])
    frame.attach_body(robot_spec.body(robot.spec.base), "", "")
    scene.body(robot.spec.base).add_freejoint(name=BASE_FREE)


def sole_geoms(model: mujoco.MjModel) -> NDArray[np.int_]:
    """The added sole boxes' geom ids."""
    return np.array([g for g in range(model.ngeom)
                     if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").startswith(SOLE_PREFIX)],
                    dtype=int)


def sole_lift_mm(base_pos: NDArray[np.float64], base_quat: NDArray[np.float64],
                 layout: FeetLayout) -> NDArray[np.float64]:
    """Per tick, how far the highest sole corner rose above where it rested at the first tick [mm].

    The soles are rigid with the base (legs locked): a corner c in the base frame is at
    p + R(quat)·c in the world. A robot rocking onto its toes lifts its heels: a sole leaving the
    floor is the feet's tipping (the plate's rim lift, :func:`heavylift.analysis.support_metrics.rim_lift_mm`).
    """
    pos = np.asarray(base_pos, dtype=float)
    quat = np.asarray(base_quat, dtype=float)
    if not len(pos):
        return np.zeros(0)
    w, x, y, z = quat[:, 0], quat[:, 1], quat[:, 2], quat[:, 3]
    r_z = np.stack([2.0 * (x * z - w * y), 2.0 * (y * z + w * x), 1.0 - 2.0 * (x * x + y * y)], axis=1)
    corners = np.vstack(layout.corners)  # (4·N, 3)
    height = pos[:, 2:3] + r_z @ corners.T  # world z of every corner, per tick
    rise = height - height[0]
    return 1e3 * np.maximum(rise.max(axis=1), 0.0)
