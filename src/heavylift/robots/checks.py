"""Checks of a :class:`~heavylift.robots.spec.RobotSpec` against its model file.

Each mistake is one line naming the mapping file and key: an unknown joint, body or site, a joint
in two roles, a non-revolute mapped joint, a mapped joint outside the base's subtree, an arm
that is not a chain from shoulder to wrist, a palm not on its arm's chain, a value outside a
joint's range, or a mapped joint without any torque limit. :func:`load_robot_spec` reads a
mapping (:func:`heavylift.robots.spec.read_robot_spec`) and checks it so: the validated
:class:`~heavylift.robots.spec.RobotSpec` every program uses.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from pathlib import Path
from types import MappingProxyType

import mujoco

from heavylift.exceptions import RobotSpecError
from heavylift.robots import source
from heavylift.robots.spec import SIDES, FeetSupport, RobotSpec, joint_type_name, read_robot_spec

Fail = Callable[[str, str], Exception]


@dataclass(frozen=True)
class Tree:
    """Names of a model's kinematic tree: each body's parent, each joint's body and type."""

    parent: dict[str, str]  #: body -> parent body ("" for the world's children)
    joint_body: dict[str, str]
    joint_type: dict[str, int]
    joint_range: dict[str, tuple[float, float] | None]  #: [rad or m], None if unlimited
    sites: set[str]

    def ancestors(self, body: str) -> list[str]:
        out = []
        while self.parent.get(body):
            body = self.parent[body]
            out.append(body)
        return out

    def below(self, body: str, top: str) -> bool:
        """True if ``body`` is ``top`` or one of its descendants."""
        return body == top or top in self.ancestors(body)


def tree_of(spec: mujoco.MjSpec) -> Tree:
    """Walk an MjSpec's body tree (the world excluded)."""
    scale = source.angle_scale(spec)
    parent: dict[str, str] = {}
    joint_body: dict[str, str] = {}
    joint_type: dict[str, int] = {}
    joint_range: dict[str, tuple[float, float] | None] = {}
    sites: set[str] = {s.name for s in spec.sites}

    def walk(body: mujoco.MjsBody, up: str) -> None:
        parent[body.name] = up
        for j in body.joints:
            joint_body[j.name] = body.name
            joint_type[j.name] = int(j.type)
            limited = j.limited == mujoco.mjtLimited.mjLIMITED_TRUE or (
                j.limited == mujoco.mjtLimited.mjLIMITED_AUTO and tuple(j.range) != (0.0, 0.0))
            s = scale if j.type == mujoco.mjtJoint.mjJNT_HINGE else 1.0
            joint_range[j.name] = (float(j.range[0]) * s, float(j.range[1]) * s) if limited else None
        for child in body.bodies:
            walk(child, body.name)

    for top in spec.worldbody.bodies:
        walk(top, "")
    return Tree(parent, joint_body, joint_type, joint_range, sites)


def _check_value(tree: Tree, fail: Fail, key: str, joint: str, value: float) -> None:
    rng = tree.joint_range.get(joint)
    if rng is not None and not rng[0] - 1e-12 <= value <= rng[1] + 1e-12:
        raise fail(key, f"{value} is outside the joint's range [{rng[0]:.6g}, {rng[1]:.6g}]")


def check_against_model(spec: RobotSpec, mj: mujoco.MjSpec, fail: Fail) -> dict[str, float]:
    """Validate the mapping against the parsed model; return the torque limit of each mapped joint.

    Torque limits [N·m]: the mapping's ``torque_limits`` first, else the model's
    (:func:`heavylift.robots.source.model_torque_limit`).
    """
    tree = tree_of(mj)
    if spec.base not in tree.parent:
        raise fail("base", f"no body named '{spec.base}' in {spec.model.file.name}")
    if tree.parent[spec.base]:
        raise fail("base", f"body '{spec.base}' is not a root body of the model (its parent is "
                   f"'{tree.parent[spec.base]}'); map the robot's root link")
    role: dict[str, str] = {}
    groups = ([("trunk", spec.trunk)] + [(f"arms.{s}", spec.arms[s]) for s in SIDES]
              + [(f"legs.{s}", spec.legs[s]) for s in SIDES if s in spec.legs])
    for group, joints in groups:
        for i, name in enumerate(joints):
            key = f"{group}[{i}]"
            if name in role:
                raise fail(key, f"joint '{name}' is already mapped as {role[name]}")
            role[name] = key
            if name not in tree.joint_body:
                raise fail(key, f"no joint named '{name}' in {spec.model.file.name}")
            if tree.joint_type[name] != mujoco.mjtJoint.mjJNT_HINGE:
                raise fail(key, f"joint '{name}' is {joint_type_name(tree.joint_type[name])}; "
                           f"mapped joints must be revolute")
            if not tree.below(tree.joint_body[name], spec.base):
                raise fail(key, f"joint '{name}' does not move a body below the base '{spec.base}'")
    _check_leg_chains(spec, tree, fail)
    for side in SIDES:
        arm = spec.arms[side]
        for i in range(1, len(arm)):
            if not tree.below(tree.joint_body[arm[i]], tree.joint_body[arm[i - 1]]):
                raise fail(f"arms.{side}[{i}]", f"joint '{arm[i]}' is not below '{arm[i - 1]}': "
                           f"list an arm from shoulder to wrist along one chain")
        palm = spec.palms[side]
        if palm.body not in tree.parent:
            raise fail(f"palms.{side}.body", f"no body named '{palm.body}' in {spec.model.file.name}")
        if not tree.below(palm.body, tree.joint_body[arm[-1]]):
            raise fail(f"palms.{side}.body", f"body '{palm.body}' is not on the {side} arm's chain "
                       f"(below joint '{arm[-1]}')")
        pad = spec.forearms[side] if spec.forearms is not None else None
        if pad is not None:
            if pad.body not in tree.parent:
                raise fail(f"forearms.{side}.body", f"no body named '{pad.body}' in {spec.model.file.name}")
            if not tree.below(pad.body, tree.joint_body[arm[0]]):
                raise fail(f"forearms.{side}.body", f"body '{pad.body}' is not on the {side} arm's chain "
                           f"(below joint '{arm[0]}')")
    for name, value in spec.locked.items():
        key = f"locked.{name}"
        if name in role:
            raise fail(key, f"joint '{name}' is mapped as {role[name]}; a joint has one role")
        if name not in tree.joint_body:
            raise fail(key, f"no joint named '{name}' in {spec.model.file.name}")
        if tree.joint_type[name] not in (mujoco.mjtJoint.mjJNT_HINGE, mujoco.mjtJoint.mjJNT_SLIDE):
            raise fail(key, f"joint '{name}' is {joint_type_name(tree.joint_type[name])}; only "
                       f"revolute and prismatic joints take a locked value")
        _check_value(tree, fail, key, name, value)
    for name, value in spec.home.items():
        key = f"home.{name}"
        if name not in role:
            why = "is locked: set its value under locked" if name in tree.joint_body else "is not a mapped joint"
            raise fail(key, f"joint '{name}' {why}")
        _check_value(tree, fail, key, name, value)
    for name in spec.torque_limits:
        if name not in role:
            raise fail(f"torque_limits.{name}", f"joint '{name}' is not a mapped joint")
    limits: dict[str, float] = {}
    for name in spec.joint_names + spec.leg_joints:
        lim = spec.torque_limits.get(name)
        if lim is None:
            lim = source.model_torque_limit(mj, name)
        if lim is None:
            raise fail(f"torque_limits.{name}", "no torque limit in the mapping nor in the model "
                       "(URDF effort, MJCF actuator ctrlrange/forcerange)")
        limits[name] = lim
    if isinstance(spec.support, FeetSupport):
        for i, sole in enumerate(spec.support.soles):
            if sole.body not in tree.parent:
                raise fail(f"support.soles[{i}]", f"no body named '{sole.body}' in {spec.model.file.name}")
        for i, ft in enumerate(spec.support.ft):
            if ft.site is not None and ft.site not in tree.sites:
                raise fail(f"support.ft[{i}]", f"no site named '{ft.site}' in {spec.model.file.name} "
                           f"(URDF files have no sites: give {{body: NAME, pos: [x, y, z]}})")
            if ft.body is not None and ft.body not in tree.parent:
                raise fail(f"support.ft[{i}]", f"no body named '{ft.body}' in {spec.model.file.name}")
    return limits


def _check_leg_chains(spec: RobotSpec, tree: Tree, fail: Fail) -> None:
    """Each leg is one chain, hip to ankle; the soles (feet support) hang below an ankle."""
    if not spec.legs:
        return
    for side in SIDES:
        leg = spec.legs[side]
        for i in range(1, len(leg)):
            if not tree.below(tree.joint_body[leg[i]], tree.joint_body[leg[i - 1]]):
                raise fail(f"legs.{side}[{i}]", f"joint '{leg[i]}' is not below '{leg[i - 1]}': "
                           f"list a leg from hip to ankle along one chain")
    if isinstance(spec.support, FeetSupport):
        ankles = [tree.joint_body[spec.legs[s][-1]] for s in SIDES]
        for i, sole in enumerate(spec.support.soles):
            if sole.body in tree.parent and not any(tree.below(sole.body, a) for a in ankles):
                raise fail(f"support.soles[{i}]", f"body '{sole.body}' is below neither leg's last joint "
                           f"({', '.join(spec.legs[s][-1] for s in SIDES)}): a sole hangs below an ankle")


def load_robot_spec(path_or_name: str | Path) -> RobotSpec:
    """Read and validate a robot mapping: a shipped profile name (``g1``) or a YAML path.

    The torque limits the model gives (URDF effort, MJCF actuator range) fill the ones the
    mapping leaves out [N·m].

    Raises:
        RobotSpecError: one line ``FILE: KEY: why`` for any mistake in the file or any mismatch
            with its model (see :func:`check_against_model`).
    """
    spec = read_robot_spec(path_or_name)

    def fail(key: str, why: str) -> RobotSpecError:
        return RobotSpecError(f"{spec.source}: {key}: {why}")

    mj = source.load_spec(spec.model.file, spec.model.packages, fail)
    limits = check_against_model(spec, mj, fail)
    return replace(spec, torque_limits=MappingProxyType(limits))
