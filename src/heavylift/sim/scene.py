"""The simulated plant: the robot on its loose base plate, a floor, an object and its support.

The robot MJCF stays the single source of the robot; this module wraps its ``base`` body into a
free-floating plate and adds the world around it, as MJCF text (kept in every run folder, so a
run can be re-opened in MuJoCo's viewer as it was simulated).
"""

from __future__ import annotations

import copy
import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.checks import require_positive
from heavylift.core.friction import SOLIMP_FRICTION, SOLREF_FRICTION, JointFriction
from heavylift.core.model import (
    BASE_BODY,
    FT_SITE,
    JOINT_NAMES,
    actuated_indices,
    actuator_indices,
    default_robot_path,
    load_mjcf,
)
from heavylift.exceptions import ModelError, ParameterError

#: Robot models shipped in ``heavylift/assets``, by the name a scenario's ``robot.model`` may give.
#: The gripper variant's finger position servos (robot_gripper.xml), both hands.
GRIPPER_ACTUATORS = ("left_finger_upper", "left_finger_lower", "right_finger_upper", "right_finger_lower")


@dataclass(frozen=True)
class PlateSpec:
    """The circular base plate, resting unbolted on the floor.

    Attributes:
        radius: plate radius [m] (SPEC.md: 0.25 m; the paper's text says 0.125 m).
        thickness: plate thickness [m]; the robot base and F/T sensor sit on its top face.
        mass: plate mass [kg] (below the F/T sensor, so not part of m_rob).
        rim_contacts: number of small contact spheres on the rim; a bare cylinder touches a plane
            at three points, which would make the support polygon a triangle.
        friction: plate-floor sliding friction coefficient [-].
    """

    radius: float = 0.25
    thickness: float = 0.02
    mass: float = 10.0
    rim_contacts: int = 48
    friction: float = 0.8

    def __post_init__(self) -> None:
        require_positive("plate.radius", self.radius)
        require_positive("plate.thickness", self.thickness)
        require_positive("plate.mass", self.mass)
        require_positive("plate.friction", self.friction)
        if self.rim_contacts < 8:
            raise ParameterError(f"plate.rim_contacts must be >= 8, got {self.rim_contacts}")


@dataclass(frozen=True)
class ObjectSpec:
    """A rigid box to pick up, resting on a support stand.

    Attributes:
        mass: true mass [kg] (the controller never reads it).
        size: full extents (x, y, z) [m]; the palms squeeze it along y.
        x, y, z: centre position in the world frame [m].
        friction: sliding friction coefficient of the box surface [-] (MuJoCo takes the larger
            of the two geoms' values for a contact).
        com_offset: where the mass sits, from the box's geometric centre in the box frame [m]
            (the body's inertial ``pos``; the inertia is the uniform box's, about that point).
    """

    mass: float = 20.0
    size: tuple[float, float, float] = (0.20, 0.30, 0.20)
    x: float = 0.60
    y: float = 0.0
    z: float = 0.20
    friction: float = 0.6
    com_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        require_positive("object.mass", self.mass)
        for axis, value in zip("xyz", self.size):
            require_positive(f"object.size.{axis}", value)
        for axis, value, extent in zip("xyz", self.com_offset, self.size):
            if not (math.isfinite(value) and abs(value) <= extent / 2):
                raise ParameterError(f"object.com_offset.{axis} must lie inside the box (|{axis}| <= "
                                     f"size.{axis}/2 = {extent / 2:g} m), got {value!r}")
        require_positive("object.friction", self.friction)
        if self.z - self.size[2] / 2 <= 0.0:
            raise ParameterError(
                f"object.z must leave the box above the floor (z > size.z/2 = {self.size[2] / 2}), got {self.z}"
            )


@dataclass(frozen=True)
class SceneSpec:
    plate: PlateSpec = field(default_factory=PlateSpec)
    object: ObjectSpec | None = field(default_factory=ObjectSpec)
    robot_path: Path | None = None
    #: Joint friction of the plant (None: the MJCF's joint damping only).
    friction: JointFriction | None = None




def _vec(*values: float) -> str:
    return " ".join(f"{v:.6g}" for v in values)


def _cylinder_inertia(mass: float, radius: float, height: float) -> tuple[float, float, float]:
    ixx = mass * (3 * radius**2 + height**2) / 12
    return ixx, ixx, mass * radius**2 / 2


def _box_inertia(mass: float, size: tuple[float, float, float]) -> tuple[float, float, float]:
    a, b, c = size
    return mass * (b * b + c * c) / 12, mass * (a * a + c * c) / 12, mass * (a * a + b * b) / 12


def scene_xml(spec: SceneSpec) -> str:
    """MJCF text of the whole plant for ``spec``."""
    robot_path = spec.robot_path or default_robot_path()
    try:
        robot = ET.parse(robot_path).getroot()
    except (OSError, ET.ParseError) as err:
        raise ModelError(f"{robot_path}: cannot read the robot model: {err}") from None
    base = robot.find(f"./worldbody/body[@name='{BASE_BODY}']")
    if base is None:
        raise ModelError(f"{robot_path}: no top-level body named '{BASE_BODY}' in <worldbody>")
    plate = spec.plate
    half_t = plate.thickness / 2

    root = ET.Element("mujoco", model="heavylift_scene")
    for tag in ("compiler", "option", "default"):
        node = robot.find(tag)
        if node is not None:
            root.append(copy.deepcopy(node))
    visual = ET.SubElement(root, "visual")
    ET.SubElement(visual, "global", offwidth="1280", offheight="720")
    ET.SubElement(visual, "headlight", ambient="0.35 0.35 0.35", diffuse="0.5 0.5 0.5")
    asset = ET.SubElement(root, "asset")
    ET.SubElement(asset, "texture", name="grid", type="2d", builtin="checker", rgb1="0.82 0.84 0.86",
                  rgb2="0.72 0.74 0.76", width="512", height="512")
    ET.SubElement(asset, "material", name="floor", texture="grid", texrepeat="8 8", reflectance="0.05")
    world = ET.SubElement(root, "worldbody")
    ET.SubElement(world, "light", pos="1.5 -1.5 3", dir="-0.5 0.5 -1", diffuse="0.6 0.6 0.6")
    ET.SubElement(world, "camera", name="side", pos="0.45 -2.6 0.75", xyaxes="1 0 0 0 0.28 0.96")
    ET.SubElement(world, "camera", name="front_left", pos="2.0 -1.6 1.3", xyaxes="0.62 0.78 0 -0.27 0.22 0.94")
    ET.SubElement(world, "geom", name="floor", type="plane", size="4 4 0.1", material="floor",
                  contype="1", conaffinity="1", condim="3", friction=_vec(plate.friction, 0.005, 0.0001))

    body = ET.SubElement(world, "body", name="plate", pos=_vec(0, 0, half_t))
    ET.SubElement(body, "freejoint", name="plate_free")
    ET.SubElement(body, "inertial", pos="0 0 0", mass=_vec(plate.mass),
                  diaginertia=_vec(*_cylinder_inertia(plate.mass, plate.radius, plate.thickness)))
    ET.SubElement(body, "geom", name="plate_disk", type="cylinder", size=_vec(plate.radius, half_t),
                  contype="0", conaffinity="0", rgba="0.55 0.45 0.3 1")
    sphere = min(0.004, half_t)
    for i in range(plate.rim_contacts):
        angle = 2 * math.pi * i / plate.rim_contacts
        r = plate.radius - sphere
        ET.SubElement(body, "geom", name=f"plate_rim_{i}", type="sphere", size=_vec(sphere),
                      pos=_vec(r * math.cos(angle), r * math.sin(angle), -half_t + sphere),
                      contype="1", conaffinity="1", condim="3", rgba="0.3 0.25 0.2 1")
    robot_base = copy.deepcopy(base)
    robot_base.set("pos", _vec(0, 0, half_t))
    if spec.friction is not None:
        _write_joint_friction(robot_base, spec.friction, robot_path)
    body.append(robot_base)

    obj = spec.object
    if obj is not None:
        sx, sy, sz = obj.size
        bottom = obj.z - sz / 2
        stand = ET.SubElement(world, "body", name="support", pos=_vec(obj.x, obj.y, bottom / 2))
        # narrower than the box in y so the palms close on the box, never on the stand
        ET.SubElement(stand, "geom", name="support", type="box", size=_vec(sx / 2 * 0.8, sy / 2 * 0.6, bottom / 2),
                      contype="1", conaffinity="1", condim="3", friction="0.5 0.005 0.0001",
                      rgba="0.45 0.5 0.45 1")
        box = ET.SubElement(world, "body", name="object", pos=_vec(obj.x, obj.y, obj.z))
        ET.SubElement(box, "freejoint", name="object_free")
        ET.SubElement(box, "inertial", pos=_vec(*obj.com_offset), mass=_vec(obj.mass),
                      diaginertia=_vec(*_box_inertia(obj.mass, obj.size)))
        ET.SubElement(box, "geom", name="object", type="box", size=_vec(sx / 2, sy / 2, sz / 2),
                      contype="1", conaffinity="1", condim="3", friction=_vec(obj.friction, 0.005, 0.0001),
                      rgba="0.8 0.55 0.2 1")
        ET.SubElement(box, "site", name="object_centre", size="0.01", rgba="1 1 0 1")

    for tag in ("contact", "actuator", "sensor"):
        node = robot.find(tag)
        if node is not None:
            root.append(copy.deepcopy(node))
    ET.indent(root)
    return ET.tostring(root, encoding="unicode")


def _write_joint_friction(robot_base: ET.Element, friction: JointFriction, robot_path: Path) -> None:
    """Write the breakaway level and the viscous friction onto the 19 joints (heavylift.core.friction).

    The damping written is the MJCF's own (resolved through its default classes by compiling
    the robot alone) plus the friction's viscous coefficient, so ``scene.xml`` states the
    plant as simulated; the per-tick Stribeck drop of ``frictionloss`` happens at run time.
    """
    alone = load_mjcf(robot_path)
    joints = {j.get("name"): j for j in robot_base.iter("joint")}
    for i, name in enumerate(JOINT_NAMES):
        joint = joints.get(name)
        if joint is None:
            raise ModelError(f"{robot_path}: no joint named '{name}' under '{BASE_BODY}'")
        dof = alone.jnt_dofadr[mujoco.mj_name2id(alone, mujoco.mjtObj.mjOBJ_JOINT, name)]
        joint.set("frictionloss", _vec(friction.static[i]))
        joint.set("damping", _vec(alone.dof_damping[dof] + friction.viscous[i]))
        joint.set("solreffriction", _vec(*SOLREF_FRICTION))
        joint.set("solimpfriction", _vec(*SOLIMP_FRICTION))


@dataclass
class Scene:
    """A compiled plant and the indices the simulation needs to read and drive it."""

    spec: SceneSpec
    xml: str
    model: mujoco.MjModel
    qpos_idx: NDArray[np.int_]
    dof_idx: NDArray[np.int_]
    actuator_idx: NDArray[np.int_]
    plate_body: int
    object_body: int
    floor_geom: int
    rim_geoms: NDArray[np.int_]
    ft_force_adr: int
    ft_torque_adr: int
    plate_qpos_adr: int
    object_qpos_adr: int
    #: The gripper's finger servos (:data:`GRIPPER_ACTUATORS`), empty for the flat-palm robot.
    gripper_actuators: NDArray[np.int_] = field(default_factory=lambda: np.zeros(0, dtype=int))


def build_scene(spec: SceneSpec | None = None) -> Scene:
    """Compile the plant for ``spec`` (default: Table 1's 20 kg box on a 0.25 m plate).

    Every :class:`ModelError` names the robot's MJCF file.
    """
    spec = spec or SceneSpec()
    try:
        return _build_scene(spec)
    except ModelError as err:
        path = str(spec.robot_path or default_robot_path())
        raise (err if str(err).startswith(path) else ModelError(f"{path}: {err}")) from None


def _build_scene(spec: SceneSpec) -> Scene:
    xml = scene_xml(spec)
    try:
        model = mujoco.MjModel.from_xml_string(xml)
    except ValueError as err:
        raise ModelError(f"{spec.robot_path or default_robot_path()}: MuJoCo rejected the scene: "
                         + " ".join(str(err).split())) from None
    name2id = lambda kind, name: mujoco.mj_name2id(model, kind, name)  # noqa: E731
    qpos_idx, dof_idx = actuated_indices(model)
    rim = np.array([name2id(mujoco.mjtObj.mjOBJ_GEOM, f"plate_rim_{i}") for i in range(spec.plate.rim_contacts)])
    force = name2id(mujoco.mjtObj.mjOBJ_SENSOR, "ft_force")
    torque = name2id(mujoco.mjtObj.mjOBJ_SENSOR, "ft_torque")
    if force < 0 or torque < 0:
        raise ModelError(f"robot model needs force and torque sensors 'ft_force'/'ft_torque' at site '{FT_SITE}'")
    obj_body = name2id(mujoco.mjtObj.mjOBJ_BODY, "object")
    obj_joint = name2id(mujoco.mjtObj.mjOBJ_JOINT, "object_free")
    return Scene(
        spec=spec,
        xml=xml,
        model=model,
        qpos_idx=qpos_idx,
        dof_idx=dof_idx,
        actuator_idx=actuator_indices(model),
        plate_body=name2id(mujoco.mjtObj.mjOBJ_BODY, "plate"),
        object_body=obj_body,
        floor_geom=name2id(mujoco.mjtObj.mjOBJ_GEOM, "floor"),
        rim_geoms=rim,
        ft_force_adr=int(model.sensor_adr[force]),
        ft_torque_adr=int(model.sensor_adr[torque]),
        plate_qpos_adr=int(model.jnt_qposadr[name2id(mujoco.mjtObj.mjOBJ_JOINT, "plate_free")]),
        object_qpos_adr=int(model.jnt_qposadr[obj_joint]) if obj_joint >= 0 else -1,
        gripper_actuators=_gripper_actuators(model),
    )


def _gripper_actuators(model: mujoco.MjModel) -> NDArray[np.int_]:
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name) for name in GRIPPER_ACTUATORS]
    found = [i for i in ids if i >= 0]
    if found and len(found) != len(ids):
        raise ModelError(f"robot model has only some of the gripper actuators {', '.join(GRIPPER_ACTUATORS)}")
    return np.asarray(found, dtype=int)


def finger_qpos_addresses(model: mujoco.MjModel) -> NDArray[np.int_]:
    """qpos addresses of the finger joints the gripper actuators drive, (left, right) x (upper,
    lower) as the log's ``finger_q`` holds them; an empty (0, 2) array for a robot without grippers."""
    actuators = _gripper_actuators(model)
    joints = model.actuator_trnid[actuators, 0]
    return np.asarray(model.jnt_qposadr[joints], dtype=int).reshape(-1, 2)
