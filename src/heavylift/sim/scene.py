"""The simulated plant: the robot on its loose base plate, a floor, an object and its support.

The robot's model stays the single source of the robot (:class:`heavylift.robots.RobotLayout`);
this module wraps its base body into a free-floating plate and adds the world around it. An MJCF
written for heavylift (the shipped robot) is spliced in as MJCF text; a robot compiled from its
mapping (:func:`heavylift.robots.build_robot`) is attached to the plate through MuJoCo's
``MjSpec`` (exact numbers: MJCF text keeps 6 digits). The scene's MJCF text is kept in every run
folder, so a run can be re-opened in MuJoCo's viewer as it was simulated.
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
from heavylift.core.model import DEFAULT_SPEC, actuated_indices, actuator_indices
from heavylift.exceptions import ModelError, ParameterError
from heavylift.robots.layout import RobotLayout, robot_layout
from heavylift.sim.feet import BASE_FREE, attach_on_feet, sole_geoms

#: Simulation options of a scene whose robot file brings none (a URDF): the shipped robot's
#: (robot.xml's ``<option>``): implicit damping, elliptic friction cones, a high impedance ratio
#: so a squeeze grasp does not creep (MuJoCo's ``impratio``).
SCENE_OPTION = {"timestep": "0.001", "integrator": "implicitfast", "cone": "elliptic", "impratio": "100"}
#: Rotor inertia reflected through the gearbox [kg·m²] given to a mapped joint whose model file
#: has none (URDF has no armature): a real joint drive always has some, and without it a light
#: wrist link would make the 1 kHz joint-damping loop unstable. The shipped robot's wrist value
#: (robot.xml's ``wrist`` class). The plant's only: the controller's eq. 8 needs no mass matrix.
DEFAULT_ARMATURE = 0.02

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
    #: The robot (None: the default robot, ``robot_path`` its MJCF variant).
    robot: RobotLayout | None = None

    def layout(self) -> RobotLayout:
        """The robot of this scene."""
        return self.robot if self.robot is not None else robot_layout(DEFAULT_SPEC, self.robot_path)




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
    layout = spec.layout()
    if layout.path is None:
        return _attached_scene(spec, layout)[0]
    return ET.tostring(_spliced_root(spec, layout), encoding="unicode")


def _spliced_root(spec: SceneSpec, layout: RobotLayout) -> ET.Element:
    """The scene with an MJCF robot written for heavylift spliced in as XML."""
    assert layout.path is not None
    robot_path = layout.path
    try:
        robot = ET.parse(robot_path).getroot()
    except (OSError, ET.ParseError) as err:
        raise ModelError(f"{robot_path}: cannot read the robot model: {err}") from None
    base = robot.find(f"./worldbody/body[@name='{layout.base}']")
    if base is None:
        raise ModelError(f"{robot_path}: no top-level body named '{layout.base}' in <worldbody>")
    root, body = _world(spec, robot)
    robot_base = copy.deepcopy(base)
    robot_base.set("pos", _vec(0, 0, spec.plate.thickness / 2 + layout.lift))
    if spec.friction is not None:
        _write_joint_friction(robot_base, spec.friction, layout)
    body.append(robot_base)
    _add_object(root.find("worldbody"), spec.object)  # type: ignore[arg-type]
    for tag in ("contact", "actuator", "sensor"):
        node = robot.find(tag)
        if node is not None:
            root.append(copy.deepcopy(node))
    ET.indent(root)
    return root


def _world(spec: SceneSpec, robot: ET.Element | None) -> tuple[ET.Element, ET.Element]:
    """The scene's root (compiler, option and defaults of ``robot``, else :data:`SCENE_OPTION`),
    floor, lights, cameras and the free plate; returns (root, plate body)."""
    plate = spec.plate
    half_t = plate.thickness / 2

    root = ET.Element("mujoco", model="heavylift_scene")
    if robot is not None:
        for tag in ("compiler", "option", "default"):
            node = robot.find(tag)
            if node is not None:
                root.append(copy.deepcopy(node))
    else:
        ET.SubElement(root, "option", dict(SCENE_OPTION))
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
    return root, body


def _add_object(world: ET.Element, obj: ObjectSpec | None) -> None:
    """The box and the stand it rests on."""
    if obj is None:
        return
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


def _attached_scene(spec: SceneSpec, layout: RobotLayout) -> tuple[str, mujoco.MjModel]:
    """The scene with a compiled robot attached to the plate through ``MjSpec``: (MJCF text, model)."""
    import warnings

    root, _ = _world(spec, None)
    _add_object(root.find("worldbody"), spec.object)  # type: ignore[arg-type]
    ET.indent(root)
    scene = mujoco.MjSpec.from_string(ET.tostring(root, encoding="unicode"))
    robot = layout.mjspec()
    assert robot is not None
    # names stay the robot's own: no prefix on the attached body, and MuJoCo's notice about that
    # (from Python and from C) is not for the user
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(lambda _message: None)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UserWarning)
            return _attach(scene, robot, spec, layout)
    finally:
        mujoco.set_mju_user_warning(previous)


def _attach(scene: mujoco.MjSpec, robot: mujoco.MjSpec, spec: SceneSpec, layout: RobotLayout
            ) -> tuple[str, mujoco.MjModel]:
    if layout.support.kind == "feet":  # on its own soles, no plate (heavylift.sim.feet)
        assert layout.built is not None
        attach_on_feet(scene, robot, layout.built, spec.plate.friction)
    else:
        frame = scene.body("plate").add_frame(pos=[0.0, 0.0, spec.plate.thickness / 2 + layout.lift])
        frame.attach_body(robot.body(layout.base), "", "")
    for name in layout.joint_names:
        joint = scene.joint(name)
        if not joint.armature:
            joint.armature = DEFAULT_ARMATURE
    if spec.friction is not None:
        alone = layout.model()
        for i, name in enumerate(layout.joint_names):
            joint = scene.joint(name)
            dof = alone.jnt_dofadr[mujoco.mj_name2id(alone, mujoco.mjtObj.mjOBJ_JOINT, name)]
            joint.frictionloss = float(spec.friction.static[i])
            joint.damping = float(alone.dof_damping[dof] + spec.friction.viscous[i])
            joint.solref_friction = list(SOLREF_FRICTION)
            joint.solimp_friction = list(SOLIMP_FRICTION)
    try:
        model = scene.compile()
    except ValueError as err:
        raise ModelError(f"{layout.source}: MuJoCo rejected the scene: {' '.join(str(err).split())}") from None
    return str(scene.to_xml()), model


def _write_joint_friction(robot_base: ET.Element, friction: JointFriction, layout: RobotLayout) -> None:
    """Write the breakaway level and the viscous friction onto the mapped joints (heavylift.core.friction).

    The damping written is the MJCF's own (resolved through its default classes by compiling
    the robot alone) plus the friction's viscous coefficient, so ``scene.xml`` states the
    plant as simulated; the per-tick Stribeck drop of ``frictionloss`` happens at run time.
    """
    robot_path = layout.source
    alone = layout.model()
    joints = {j.get("name"): j for j in robot_base.iter("joint")}
    for i, name in enumerate(layout.joint_names):
        joint = joints.get(name)
        if joint is None:
            raise ModelError(f"{robot_path}: no joint named '{name}' under '{layout.base}'")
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
    #: (force, torque) sensordata addresses of every F/T sensor, in the mapping's order (the
    #: first is :attr:`ft_force_adr`/:attr:`ft_torque_adr`)
    ft_adrs: tuple[tuple[int, int], ...] = ()
    #: the palm sites, left and right
    palm_sites: tuple[int, int] = (-1, -1)
    #: the robot
    robot: RobotLayout | None = None


def build_scene(spec: SceneSpec | None = None) -> Scene:
    """Compile the plant for ``spec`` (default: Table 1's 20 kg box on a 0.25 m plate).

    Every :class:`ModelError` names the robot's model file.
    """
    spec = spec or SceneSpec()
    try:
        layout = spec.layout()
        return _build_scene(spec, layout)
    except ModelError as err:
        robot = spec.robot.source if spec.robot is not None else None
        path = str(robot or spec.robot_path or robot_layout(DEFAULT_SPEC).source)
        raise (err if str(err).startswith(path) else ModelError(f"{path}: {err}")) from None


def _build_scene(spec: SceneSpec, layout: RobotLayout) -> Scene:
    if layout.path is None:
        xml, model = _attached_scene(spec, layout)
    else:
        xml = ET.tostring(_spliced_root(spec, layout), encoding="unicode")
        try:
            model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as err:
            raise ModelError(f"{layout.source}: MuJoCo rejected the scene: " + " ".join(str(err).split())) from None
    name2id = lambda kind, name: mujoco.mj_name2id(model, kind, name)  # noqa: E731
    qpos_idx, dof_idx = actuated_indices(model, layout.joint_names)
    rim = np.array([name2id(mujoco.mjtObj.mjOBJ_GEOM, f"plate_rim_{i}") for i in range(spec.plate.rim_contacts)])
    # on feet the base stands for the plate (its pose logged, its tilt watched), the soles for the rim
    feet = layout.support.kind == "feet"
    if feet:
        rim = sole_geoms(model)
    support_body, support_joint = (layout.base, BASE_FREE) if feet else ("plate", "plate_free")
    adrs = []
    for force_name, torque_name in layout.ft_sensors:
        force = name2id(mujoco.mjtObj.mjOBJ_SENSOR, force_name)
        torque = name2id(mujoco.mjtObj.mjOBJ_SENSOR, torque_name)
        if force < 0 or torque < 0:
            raise ModelError(f"robot model needs force and torque sensors '{force_name}'/'{torque_name}'")
        adrs.append((int(model.sensor_adr[force]), int(model.sensor_adr[torque])))
    obj_body = name2id(mujoco.mjtObj.mjOBJ_BODY, "object")
    obj_joint = name2id(mujoco.mjtObj.mjOBJ_JOINT, "object_free")
    return Scene(
        spec=spec,
        xml=xml,
        model=model,
        qpos_idx=qpos_idx,
        dof_idx=dof_idx,
        actuator_idx=actuator_indices(model, layout.joint_names),
        plate_body=name2id(mujoco.mjtObj.mjOBJ_BODY, support_body),
        object_body=obj_body,
        floor_geom=name2id(mujoco.mjtObj.mjOBJ_GEOM, "floor"),
        rim_geoms=rim,
        ft_force_adr=adrs[0][0],
        ft_torque_adr=adrs[0][1],
        plate_qpos_adr=int(model.jnt_qposadr[name2id(mujoco.mjtObj.mjOBJ_JOINT, support_joint)]),
        object_qpos_adr=int(model.jnt_qposadr[obj_joint]) if obj_joint >= 0 else -1,
        gripper_actuators=_gripper_actuators(model),
        ft_adrs=tuple(adrs),
        palm_sites=(name2id(mujoco.mjtObj.mjOBJ_SITE, layout.palm_sites["left"]),
                    name2id(mujoco.mjtObj.mjOBJ_SITE, layout.palm_sites["right"])),
        robot=layout,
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
