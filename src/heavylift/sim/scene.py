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
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.friction import SOLIMP_FRICTION, SOLREF_FRICTION, JointFriction
from heavylift.core.model import DEFAULT_SPEC, actuated_indices, actuator_indices
from heavylift.exceptions import ModelError, names_a_file
from heavylift.robots.layout import RobotLayout, robot_layout
from heavylift.sim.feet import BASE_FREE, attach_on_feet, sole_geoms
from heavylift.sim.world import ObjectSpec as ObjectSpec  # re-exported: the scene's parts
from heavylift.sim.world import PlateSpec as PlateSpec
from heavylift.sim.world import add_object, vec_text, world_root

#: Rotor inertia reflected through the gearbox [kg·m²] given to a mapped joint whose model file
#: has none (URDF has no armature): a real joint drive always has some, and without it a light
#: wrist link would make the 1 kHz joint-damping loop unstable. The shipped robot's wrist value
#: (robot.xml's ``wrist`` class). The plant's only: the controller's eq. 8 needs no mass matrix.
DEFAULT_ARMATURE = 0.02

#: Robot models shipped in ``heavylift/assets``, by the name a scenario's ``robot.model`` may give.
#: The gripper variant's finger position servos (robot_gripper.xml), both hands.
GRIPPER_ACTUATORS = ("left_finger_upper", "left_finger_lower", "right_finger_upper", "right_finger_lower")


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
    root, body = world_root(spec.plate, robot)
    robot_base = copy.deepcopy(base)
    robot_base.set("pos", vec_text(0, 0, spec.plate.thickness / 2 + layout.lift))
    if spec.friction is not None:
        _write_joint_friction(robot_base, spec.friction, layout)
    body.append(robot_base)
    add_object(root.find("worldbody"), spec.object)  # type: ignore[arg-type]
    for tag in ("contact", "actuator", "sensor"):
        node = robot.find(tag)
        if node is not None:
            root.append(copy.deepcopy(node))
    ET.indent(root)
    return root


def _attached_scene(spec: SceneSpec, layout: RobotLayout) -> tuple[str, mujoco.MjModel]:
    """The scene with a compiled robot attached to the plate through ``MjSpec``: (MJCF text, model)."""
    import warnings

    root, _ = world_root(spec.plate, None)
    add_object(root.find("worldbody"), spec.object)  # type: ignore[arg-type]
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
            # MjsJoint.damping is a 3-vector in MuJoCo 4 (the linear coefficient first): only that one changes
            damping = np.array(joint.damping, dtype=float, ndmin=1)
            damping[0] = float(alone.dof_damping[dof] + spec.friction.viscous[i])
            joint.damping = damping if damping.size > 1 else float(damping[0])
            joint.solref_friction = list(SOLREF_FRICTION)
            # MJCF's solimpfriction may give 3 of its 5 numbers (the rest MuJoCo's defaults, 0.5 and 2); MjSpec wants 5
            joint.solimp_friction = [*SOLIMP_FRICTION, 0.5, 2.0][:5]
    try:
        model = scene.compile()
    except ValueError as err:
        raise ModelError(f"{layout.source}: MuJoCo rejected the scene: {' '.join(str(err).split())}") from None
    return str(scene.to_xml()), model


def _write_joint_friction(robot_base: ET.Element, friction: JointFriction, layout: RobotLayout) -> None:
    """Write the breakaway level and the viscous friction onto the mapped joints (heavylift.core.control.friction).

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
        joint.set("frictionloss", vec_text(friction.static[i]))
        joint.set("damping", vec_text(alone.dof_damping[dof] + friction.viscous[i]))
        joint.set("solreffriction", vec_text(*SOLREF_FRICTION))
        joint.set("solimpfriction", vec_text(*SOLIMP_FRICTION))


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
        raise (err if str(err).startswith(path) or names_a_file(str(err)) else ModelError(f"{path}: {err}")) from None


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
