"""One robot as a run needs it: the model both the controller and the plant are built from, and the
names of the frames and sensors they read (docs/design.md, "Robot mapping files").

:func:`robot_layout` turns a mapping (a shipped profile name or a YAML path) into a
:class:`RobotLayout`. Two kinds of model file reach a run:

* an MJCF **written for heavylift** — it carries an ``ft_sensor`` site on the base body with
  ``ft_force``/``ft_torque`` sensors, a site on each palm body at the mapping's palm ``pos`` (or
  that body's only site) and a motor on each mapped joint (the shipped ``robot.xml`` and its
  gripper variant): it is used as written, so the shipped robot simulates exactly as it always has;
* any other URDF or MJCF: compiled by :func:`heavylift.robots.build_robot` (locked joints
  removed, palm sites and pads, F/T sites and sensors, one motor per mapped joint).

Either way the controller's model is the same robot with its base welded at the origin, and the
plant adds the plate (or floor) around that same model; nothing here names a particular robot.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ModelError
from heavylift.robots.build import BuiltRobot, build_robot
from heavylift.robots.checks import load_robot_spec
from heavylift.robots.spec import SIDES, FeetSupport, RobotSpec, Side
from heavylift.robots.support import SupportRegion, support_region

#: Names a heavylift-ready MJCF uses for its base F/T sensor (see the module docstring).
NATIVE_FT_SITE = "ft_sensor"
NATIVE_FT_SENSORS = ("ft_force", "ft_torque")
#: Palm site positions must match the mapping's ``pos`` this closely to be the palm sites [m].
_SITE_MATCH = 1e-9


@dataclass(frozen=True, eq=False)
class RobotLayout:
    """A robot ready to be simulated and controlled (see the module docstring).

    Vectors are in the paper's joint order ``[left arm, right arm, trunk]`` (:attr:`joint_names`).
    """

    spec: RobotSpec
    #: the MJCF used as written, or None for a compiled robot (:attr:`built`)
    path: Path | None
    built: BuiltRobot | None
    palm_sites: Mapping[Side, str]
    #: outward pad normal of each palm in its palm frame [-] (unit)
    palm_normal: Mapping[Side, NDArray[np.float64]]
    #: direction from the palm body's origin to the palm centre, in the palm plane [-] (unit): the
    #: way the fingers point
    palm_finger: Mapping[Side, NDArray[np.float64]]
    ft_sites: tuple[str, ...]
    ft_sensors: tuple[tuple[str, str], ...]
    #: height of the base body above what the robot stands on (the plate's top face) [m]: 0 when
    #: the base sits on it, the soles' depth below the base for a humanoid standing on the plate
    lift: float
    support: SupportRegion

    @property
    def name(self) -> str:
        """The profile's name (the mapping's ``name``)."""
        return self.spec.name

    @property
    def joint_names(self) -> tuple[str, ...]:
        """The joints the controller drives: the mapping's, and the legs of an active-legs build."""
        return self.built.joint_names if self.built is not None else self.spec.joint_names

    @property
    def base(self) -> str:
        return self.spec.base

    @property
    def source(self) -> Path:
        """The model file a mistake is about."""
        return self.path if self.path is not None else self.spec.model.file

    def model(self) -> mujoco.MjModel:
        """A fresh copy of the robot alone, its base welded at the origin."""
        if self.built is not None:
            return copy_model(self.built.model)
        assert self.path is not None
        return load_mjcf_file(self.path)

    def mjspec(self) -> mujoco.MjSpec | None:
        """A copy of the compiled robot's ``MjSpec`` (None for an MJCF used as written)."""
        return self.built.mjspec.copy() if self.built is not None else None


def copy_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """An independent copy of ``model``."""
    import copy

    return copy.deepcopy(model)


def load_mjcf_file(path: str | Path) -> mujoco.MjModel:
    """Load an MJCF file, turning every failure into one :class:`ModelError` line."""
    from heavylift.robots.source import check_numbers_of_file

    path = Path(path)
    if not path.exists():
        raise ModelError(f"{path}: model file not found")
    if not path.is_file():
        raise ModelError(f"{path}: not a regular file (a folder or a device): name an MJCF model file")

    def fail(key: str, why: str) -> ModelError:
        return ModelError(why if why.startswith(str(path)) else f"{path}: {why}")

    check_numbers_of_file(path, fail, urdf=False)  # before MuJoCo warns about them
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:  # MuJoCo reports parse and compile errors as ValueError
        raise ModelError(f"{path}: MuJoCo could not load the model: {' '.join(str(err).split())}") from None


def _unit(v: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.asarray(v / np.linalg.norm(v), dtype=float)


def _finger(spec: RobotSpec, side: Side) -> NDArray[np.float64]:
    palm = spec.palms[side]
    pos, normal = np.asarray(palm.pos, dtype=float), np.asarray(palm.normal, dtype=float)
    inplane = pos - (pos @ normal) * normal
    if np.linalg.norm(inplane) < 1e-6:
        raise ModelError(f"{spec.source}: palms.{side}.pos: the palm centre lies on its body's origin "
                         "along the normal; the finger direction is undefined")
    return _unit(inplane)


def _native_sites(spec: RobotSpec, model: mujoco.MjModel) -> dict[Side, str] | str:
    """Palm site names of an MJCF written for heavylift, or why ``model`` is not one."""
    obj = mujoco.mjtObj
    base = mujoco.mj_name2id(model, obj.mjOBJ_BODY, spec.base)
    if base < 0:
        return f"robot model has no body named '{spec.base}'"
    driven = {int(model.actuator_trnid[a, 0]) for a in range(model.nu)}
    for name in spec.joint_names:
        jid = mujoco.mj_name2id(model, obj.mjOBJ_JOINT, name)
        if jid < 0:
            return f"robot model has no joint named '{name}'"
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            return f"joint '{name}' must be revolute (hinge)"
        if jid not in driven:
            return f"joint '{name}' has no actuator"
    sites: dict[Side, str] = {}
    for side in SIDES:
        palm = spec.palms[side]
        body = mujoco.mj_name2id(model, obj.mjOBJ_BODY, palm.body)
        on_body = [s for s in range(model.nsite) if model.site_bodyid[s] == body] if body >= 0 else []
        match = [s for s in on_body if np.abs(model.site_pos[s] - palm.pos).max() < _SITE_MATCH]
        if len(match) != 1:  # a variant of the robot (a gripper hand) may put its one palm site elsewhere
            match = on_body
        if len(match) != 1:
            return f"robot model has no palm site on body '{palm.body}' (at {list(palm.pos)} m, or its only site)"
        sites[side] = mujoco.mj_id2name(model, obj.mjOBJ_SITE, match[0])
    ft = mujoco.mj_name2id(model, obj.mjOBJ_SITE, NATIVE_FT_SITE)
    if ft < 0 or model.site_bodyid[ft] != base:
        return f"robot model has no site named '{NATIVE_FT_SITE}' on '{spec.base}'"
    if any(mujoco.mj_name2id(model, obj.mjOBJ_SENSOR, n) < 0 for n in NATIVE_FT_SENSORS):
        return (f"robot model needs force and torque sensors '{NATIVE_FT_SENSORS[0]}'/'{NATIVE_FT_SENSORS[1]}' "
                f"at site '{NATIVE_FT_SITE}'")
    return sites


def _lowest_point(model: mujoco.MjModel, qpos: NDArray[np.float64]) -> float:
    """Lowest z of the robot's collision geoms at ``qpos``, base at the origin [m] (bounding boxes)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    low = 0.0
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        centre, half = model.geom_aabb[g, :3], model.geom_aabb[g, 3:]
        corners = centre + np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
        world = data.geom_xpos[g] + corners @ data.geom_xmat[g].reshape(3, 3).T
        low = min(low, float(world[:, 2].min()))
    return low


def _lift(built: BuiltRobot) -> float:
    """Base height above the surface the robot stands on [m].

    Feet: the soles' depth below the base. Plate: the lowest collision point of the robot at its
    home pose if it hangs below the base (a humanoid's locked legs: the plate goes under its
    soles), else 0 (the base sits on the plate, as in the paper).
    """
    if isinstance(built.spec.support, FeetSupport):
        assert built.support.floor_z is not None
        return -built.support.floor_z
    qpos = np.zeros(built.model.nq)
    qpos[built.qpos_adr] = built.home
    return -_lowest_point(built.model, qpos)


@functools.lru_cache(maxsize=16)
def robot_layout(name_or_path: str | Path, model_file: str | Path | None = None, hold: str = "palms") -> RobotLayout:
    """The :class:`RobotLayout` of a mapping (a shipped profile name or a YAML path).

    ``model_file`` replaces the mapping's model by another MJCF written for heavylift of the same
    robot (a scenario's ``robot.model``: the gripper variant of the shipped robot, say). ``hold``
    names the frames the hands squeeze with (a scenario's ``grasp.hold``): ``palms``, or
    ``forearms``, whose pads then take the palms' place everywhere (the frames the controller
    tracks, the pads the plant collides, the ``palm`` channels of the log; docs/grasp.md).

    Raises:
        RobotSpecError: a mistake in the mapping (one line naming file and key), or a forearm
            hold on a mapping without forearm pads.
        ModelError: ``model_file`` is missing, unreadable or not written for heavylift.
    """
    spec = load_robot_spec(name_or_path).holding_with(hold)
    if hold != "palms" and model_file is not None:
        raise ModelError(f"{model_file}: robot.model replaces the mapping's model, which a forearm hold needs "
                         "(its pads are compiled into it): leave robot.model empty with grasp.hold: forearms")
    fingers = {s: _finger(spec, s) for s in SIDES}
    normals = {s: np.asarray(spec.palms[s].normal, dtype=float) for s in SIDES}
    candidate = Path(model_file) if model_file is not None else spec.model.file
    why = "not an MJCF file"
    # an MJCF written for heavylift carries palm sites only: a forearm hold compiles the robot
    if hold == "palms" and (model_file is not None or candidate.suffix.lower() == ".xml"):
        model = load_mjcf_file(candidate)
        sites = _native_sites(spec, model)
        if isinstance(sites, str):
            why = sites
        else:
            data = mujoco.MjData(model)
            mujoco.mj_kinematics(model, data)
            region = support_region(spec.support, model, data)
            return RobotLayout(spec, candidate, None, sites, normals, fingers, (NATIVE_FT_SITE,),
                               (NATIVE_FT_SENSORS,), 0.0, region)
    if model_file is not None:
        raise ModelError(f"{model_file}: {why} (robot.model must be an MJCF of the robot '{spec.name}' written "
                         "for heavylift)")
    built = build_robot(spec)
    palm = {s: mujoco.mj_id2name(built.model, mujoco.mjtObj.mjOBJ_SITE, built.palm_site[s]) for s in SIDES}
    ft = tuple(mujoco.mj_id2name(built.model, mujoco.mjtObj.mjOBJ_SITE, s) for s in built.ft_sites)
    return RobotLayout(spec, None, built, palm, normals, fingers, ft, built.ft_sensors, _lift(built),
                       built.support)


def standing_layout(name_or_path: str | Path) -> RobotLayout:
    """The :class:`RobotLayout` of a mapping with its ``legs:`` active (``build_robot(active_legs=True)``):
    the joints are ``[left arm, right arm, trunk, left leg, right leg]`` and the plant stands the
    robot on its soles (``support: feet``) with a free base.

    Raises:
        RobotSpecError: a mistake in the mapping, or no ``legs:``, or a support that is not feet.
    """
    from heavylift.exceptions import RobotSpecError

    spec = load_robot_spec(name_or_path)
    if not isinstance(spec.support, FeetSupport):
        raise RobotSpecError(f"{spec.source}: support: active legs stand on their soles: support.kind must be feet")
    built = build_robot(spec, active_legs=True)
    palm = {s: mujoco.mj_id2name(built.model, mujoco.mjtObj.mjOBJ_SITE, built.palm_site[s]) for s in SIDES}
    ft = tuple(mujoco.mj_id2name(built.model, mujoco.mjtObj.mjOBJ_SITE, s) for s in built.ft_sites)
    return RobotLayout(spec, None, built, palm, {s: np.asarray(spec.palms[s].normal, dtype=float) for s in SIDES},
                       {s: _finger(spec, s) for s in SIDES}, ft, built.ft_sensors, _lift(built), built.support)
