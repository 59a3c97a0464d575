"""``RobotSpec``: which joints and frames of a URDF/MJCF play which role (docs/design.md, "Robot mapping files").

:func:`load_robot_spec` reads a mapping YAML (or a shipped profile by name), checks it against its
model file and returns a frozen :class:`RobotSpec`. Every mistake is one
:class:`~heavylift.exceptions.RobotSpecError` line ``FILE: KEY: why``.

The joint order of q, q̇ and τ is the paper's (text under eq. 8): ``[left arm, right arm, trunk]``,
each as listed in the mapping (:attr:`RobotSpec.joint_names`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

import mujoco

from heavylift.io.safe_yaml import read_yaml_file
from heavylift.exceptions import ConfigError, RobotSpecError
from heavylift.robots import source

Side = Literal["left", "right"]
SIDES: tuple[Side, Side] = ("left", "right")
Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class ModelSource:
    """Where the model comes from: ``file`` is always the resolved absolute path."""

    file: Path
    package: str | None = None  #: installed distribution holding the model, if any
    path: str | None = None  #: the model's path inside that distribution's data
    #: roots for ``package://NAME`` URIs
    packages: Mapping[str, Path] = field(default_factory=lambda: MappingProxyType({}))


@dataclass(frozen=True)
class Palm:
    """The flat pad a hand squeezes with, in the frame of ``body``.

    The palm frame (the site the controller tracks) sits at ``pos`` with the body's orientation;
    ``normal`` (unit) points out of the pad towards the object; ``pad`` = (length, width,
    thickness) [m] of a collision box to add, whose outer face passes through ``pos``, or None.
    """

    body: str
    pos: Vec3
    normal: Vec3
    pad: Vec3 | None = None


@dataclass(frozen=True)
class PlateSupport:
    """The paper's set-up: a loose disk under the base, the F/T sensor between them."""

    radius: float  #: [m]
    kind: Literal["plate"] = "plate"


@dataclass(frozen=True)
class Sole:
    """A foot sole: from the body's collision geoms, or an explicit rectangle ``size`` [m] at ``pos``."""

    body: str
    pos: Vec3 | None = None
    size: tuple[float, float] | None = None


@dataclass(frozen=True)
class FtMount:
    """A 6-axis F/T sensor: an existing ``site``, or a new one on ``body`` at ``pos`` [m]."""

    site: str | None = None
    body: str | None = None
    pos: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class FeetSupport:
    """The robot on its own soles; one F/T sensor per sole, summed."""

    soles: tuple[Sole, ...]
    ft: tuple[FtMount, ...]
    kind: Literal["feet"] = "feet"


Support = PlateSupport | FeetSupport


@dataclass(frozen=True)
class RobotSpec:
    """A validated robot mapping (see the module docstring)."""

    name: str
    description: str
    source: Path  #: the mapping YAML itself
    model: ModelSource
    trunk: tuple[str, ...]
    arms: Mapping[Side, tuple[str, ...]]
    palms: Mapping[Side, Palm]
    base: str
    locked: Mapping[str, float]  #: listed locked joints [rad or m]; every other unmapped one is at 0
    home: Mapping[str, float]  #: start pose of listed mapped joints [rad]; others start at 0
    torque_limits: Mapping[str, float]  #: [N·m] for every mapped joint (mapping first, else model)
    support: Support
    #: the profile's pick-up defaults (the mapping's optional ``pickup:`` section): a partial
    #: scenario over :data:`PICKUP_SECTIONS`, its values checked by the scenario schema at load
    #: (:func:`heavylift.scenario.load.load_scenario`); empty where the mapping has none
    pickup: Mapping[str, Any] = field(default_factory=lambda: MappingProxyType({}))
    #: the optional forearm pads (the mapping's ``forearms:``, the same keys as ``palms``): the
    #: frames and pads of a forearm hold (a scenario's ``grasp.hold: forearms``); None where absent
    forearms: Mapping[Side, Palm] | None = None
    #: the optional leg chains (the mapping's ``legs:``), hip to ankle; empty where absent. A
    #: leg joint's standing value is under ``home:``; a fixed-base build locks the legs there
    #: (:meth:`locked_value`), a build with active legs maps them (``build_robot(active_legs=True)``)
    legs: Mapping[Side, tuple[str, ...]] = field(default_factory=lambda: MappingProxyType({}))

    @property
    def leg_joints(self) -> tuple[str, ...]:
        """The leg joints, left leg then right, each hip to ankle (empty without ``legs:``)."""
        return tuple(name for side in SIDES for name in self.legs.get(side, ()))

    def locked_value(self, name: str) -> float:
        """The value an unmapped joint is locked at [rad or m]: ``locked:``, a leg's ``home:``, else 0."""
        if name in self.locked:
            return self.locked[name]
        return self.home.get(name, 0.0) if name in self.leg_joints else 0.0

    def holding_with(self, hold: str) -> RobotSpec:
        """This mapping with the frames a hold squeezes with as its ``palms`` [-]: itself for
        ``palms``, its forearm pads for ``forearms`` (docs/grasp.md).

        Raises:
            RobotSpecError: ``forearms`` asked of a mapping without ``forearms:`` (one line).
        """
        if hold == "palms":
            return self
        if hold != "forearms":
            raise RobotSpecError(f"grasp.hold: must be palms or forearms, got {hold!r}")
        if self.forearms is None:
            raise RobotSpecError(f"{self.source}: forearms: the robot '{self.name}' names no forearm pads, so "
                                 "grasp.hold: forearms cannot run on it (add forearms: {left: ..., right: ...} "
                                 "as for palms, docs/robot-mapping.md)")
        from dataclasses import replace

        return replace(self, palms=self.forearms)

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Mapped joints in the paper's order: [left arm, right arm, trunk]."""
        return self.arms["left"] + self.arms["right"] + self.trunk

    @property
    def dof(self) -> int:
        """Number of mapped (actuated) joints."""
        return len(self.joint_names)

    @property
    def arm_joint_count(self) -> int:
        """Number of mapped arm joints, both arms: they come first in :attr:`joint_names`."""
        return len(self.arms["left"]) + len(self.arms["right"])


def shipped_profiles() -> dict[str, Path]:
    """Shipped mapping files by name (``robots/*.yaml`` in the package)."""
    folder = Path(str(resources.files("heavylift") / "robots"))
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


class _Reader:
    """Typed access to the YAML tree; every failure names the file and the dotted key."""

    def __init__(self, where: Path) -> None:
        self.where = where

    def fail(self, key: str, why: str) -> RobotSpecError:
        return RobotSpecError(f"{self.where}: {key}: {why}")

    def mapping(self, key: str, value: Any, allowed: set[str], required: frozenset[str] | set[str] = frozenset()
                ) -> dict[str, Any]:
        if not isinstance(value, dict):
            if not key:
                raise RobotSpecError(f"{self.where}: a robot mapping must be a YAML mapping (KEY: value lines: "
                                     f"name, model, trunk, arms, ...), got a {type(value).__name__}")
            raise self.fail(key, f"must be a mapping, got {type(value).__name__}")
        for k in value:
            if not isinstance(k, str) or k not in allowed:
                raise self.fail(f"{key}.{k}" if key else str(k),
                                f"unknown key (allowed: {', '.join(sorted(allowed))})")
        for k in sorted(required):
            if k not in value:
                raise self.fail(f"{key}.{k}" if key else k, "missing")
        return value

    def text(self, key: str, value: Any) -> str:
        if not isinstance(value, str) or not value:
            raise self.fail(key, f"must be a non-empty string, got {value!r}")
        return value

    def number(self, key: str, value: Any, positive: bool = False) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.fail(key, f"must be a finite number, got {value!r}")
        if positive and not value > 0:
            raise self.fail(key, f"must be > 0, got {value!r}")
        return float(value)

    def vector(self, key: str, value: Any, n: int, positive: bool = False) -> tuple[float, ...]:
        if not isinstance(value, list) or len(value) != n:
            raise self.fail(key, f"must be a list of {n} numbers, got {value!r}")
        return tuple(self.number(f"{key}[{i}]", v, positive) for i, v in enumerate(value))

    def names(self, key: str, value: Any, allow_empty: bool) -> tuple[str, ...]:
        if not isinstance(value, list) or (not value and not allow_empty):
            raise self.fail(key, f"must be a {'' if allow_empty else 'non-empty '}list of joint names")
        return tuple(self.text(f"{key}[{i}]", v) for i, v in enumerate(value))

    def values(self, key: str, value: Any, positive: bool = False) -> dict[str, float]:
        if value is None:
            return {}
        if not isinstance(value, dict):
            raise self.fail(key, "must be a mapping of joint name to number")
        return {self.text(key, k): self.number(f"{key}.{k}", v, positive) for k, v in value.items()}


_TOP = {"name", "description", "model", "trunk", "arms", "palms", "forearms", "legs", "base", "locked", "home",
        "torque_limits", "support", "pickup"}

#: Scenario sections a profile's ``pickup:`` may give (docs/robot-mapping.md, "Pick-up defaults").
PICKUP_SECTIONS = ("plate", "object", "planner", "controller", "grasp", "tasks")


def _pickup(r: _Reader, raw: Any) -> dict[str, Any]:
    """The ``pickup:`` section's shape: known scenario sections, mappings, a non-empty task list.

    Its values (ranges, task keys) are the scenario schema's business and are checked when a run
    uses them, naming this file and ``pickup.KEY`` just the same.
    """
    if raw is None:
        return {}
    p = r.mapping("pickup", raw, set(PICKUP_SECTIONS))
    for key, value in p.items():
        if key == "tasks":
            if not isinstance(value, list) or not value or not all(isinstance(t, dict) for t in value):
                raise r.fail("pickup.tasks", "must be a non-empty list of task mappings")
        elif not isinstance(value, dict):
            raise r.fail(f"pickup.{key}", f"must be a mapping, got {type(value).__name__}")
    return copy.deepcopy(p)


def read_pickup_defaults(path_or_name: str | Path) -> tuple[Path, dict[str, Any]]:
    """The mapping file of a profile name or path, and its ``pickup:`` section (``{}`` if none).

    Reads the YAML only (not the model): cheap enough for every scenario load.

    Raises:
        RobotSpecError: one line ``FILE: pickup.KEY: why``, or the file is missing or unreadable.
    """
    path = _resolve_path(path_or_name)
    try:
        data = read_yaml_file(path, "robot mapping file")
    except ConfigError as err:
        raise RobotSpecError(str(err)) from None
    raw = data.get("pickup") if isinstance(data, dict) else None
    return path.resolve(), _pickup(_Reader(path), raw)


def mapping_path(path_or_name: str | Path) -> Path | None:
    """The resolved mapping file a ``robot.spec`` value names, or None if it names none."""
    try:
        return _resolve_path(path_or_name).resolve()
    except RobotSpecError:
        return None


def _model_source(r: _Reader, raw: Any) -> ModelSource:
    m = r.mapping("model", raw, {"file", "package", "path", "packages"})
    packages = {}
    if m.get("packages") is not None:
        names = set(m["packages"]) if isinstance(m["packages"], dict) else set()
        pk = r.mapping("model.packages", m["packages"], names)
        for k, v in pk.items():
            root = Path(r.text(f"model.packages.{k}", v))
            root = root if root.is_absolute() else r.where.parent / root
            if not root.is_dir():
                raise r.fail(f"model.packages.{k}", f"no such folder '{root}'")
            packages[k] = root
    has_file, has_pkg = "file" in m, "package" in m or "path" in m
    if has_file == has_pkg:
        raise r.fail("model", "give exactly one of file, or package with path")
    if has_file:
        f = Path(r.text("model.file", m["file"]))
        f = f if f.is_absolute() else r.where.parent / f
        if not f.exists():
            raise r.fail("model.file", f"model file '{f}' not found")
        if not f.is_file():
            raise r.fail("model.file", f"'{f}' is not a regular file (a folder or a device): name a URDF or MJCF")
        return ModelSource(f.resolve(), packages=MappingProxyType(packages))
    pkg = r.text("model.package", m.get("package"))
    rel = r.text("model.path", m.get("path"))
    found = source.find_in_distribution(pkg, rel)
    if found is None:
        if not source.distribution_installed(pkg):
            raise r.fail("model.package", f"'{pkg}' is not an installed distribution "
                         f"(for the shipped profiles: pip install 'heavylift[robots]')")
        raise r.fail("model.path", f"'{rel}' is not a file of the installed package '{pkg}'")
    return ModelSource(found, pkg, rel, MappingProxyType(packages))


def _palm(r: _Reader, key: str, raw: Any) -> Palm:
    p = r.mapping(key, raw, {"body", "pos", "normal", "pad"}, {"body", "pos", "normal"})
    normal = r.vector(f"{key}.normal", p["normal"], 3)
    length = math.sqrt(sum(c * c for c in normal))
    if length < 1e-9:
        raise r.fail(f"{key}.normal", "must not be the zero vector")
    unit = tuple(c / length for c in normal)
    if abs(unit[0]) > 1 - 1e-9 and p.get("pad") is not None:
        raise r.fail(f"{key}.normal", "parallel to the body's x axis: the pad's length direction is undefined")
    pad = r.vector(f"{key}.pad", p["pad"], 3, positive=True) if p.get("pad") is not None else None
    return Palm(r.text(f"{key}.body", p["body"]), r.vector(f"{key}.pos", p["pos"], 3),  # type: ignore[arg-type]
                unit, pad)  # type: ignore[arg-type]


def _forearms(r: _Reader, raw: Any) -> Mapping[Side, Palm] | None:
    """The optional ``forearms:`` section: a pad per arm, read as ``palms`` is (a pad is required:
    a forearm has no flat face of its own to squeeze with)."""
    if raw is None:
        return None
    pads = r.mapping("forearms", raw, set(SIDES), set(SIDES))
    out = {s: _palm(r, f"forearms.{s}", pads[s]) for s in SIDES}
    for s in SIDES:
        if out[s].pad is None:
            raise r.fail(f"forearms.{s}.pad", "a forearm pad needs its box (length, width, thickness) [m]")
    return MappingProxyType(out)


def _legs(r: _Reader, raw: Any, locked: Mapping[str, float]) -> Mapping[Side, tuple[str, ...]]:
    """The optional ``legs:`` section: per side a non-empty chain of joint names, hip to ankle.

    A leg joint has its standing value under ``home:``; one also under ``locked:`` is refused
    (one line naming ``legs.SIDE[i]``): a joint has one role.
    """
    if raw is None:
        return MappingProxyType({})
    legs = r.mapping("legs", raw, set(SIDES), set(SIDES))
    out = {s: r.names(f"legs.{s}", legs[s], allow_empty=False) for s in SIDES}
    for s in SIDES:
        for i, name in enumerate(out[s]):
            if name in locked:
                raise r.fail(f"legs.{s}[{i}]", f"joint '{name}' is also under locked: a leg joint's standing "
                             "value goes under home (the build locks the legs there unless they are active)")
    return MappingProxyType(out)


def _support(r: _Reader, raw: Any) -> Support:
    s = r.mapping("support", raw, {"kind", "radius", "soles", "ft"}, {"kind"})
    kind = s["kind"]
    if kind == "plate":
        r.mapping("support", s, {"kind", "radius"}, {"radius"})
        return PlateSupport(r.number("support.radius", s["radius"], positive=True))
    if kind != "feet":
        raise r.fail("support.kind", f"must be plate or feet, got {kind!r}")
    r.mapping("support", s, {"kind", "soles", "ft"}, {"soles"})
    if not isinstance(s["soles"], list) or not s["soles"]:
        raise r.fail("support.soles", "must be a non-empty list of sole bodies")
    soles = []
    for i, item in enumerate(s["soles"]):
        key = f"support.soles[{i}]"
        if isinstance(item, str):
            soles.append(Sole(item))
            continue
        d = r.mapping(key, item, {"body", "pos", "size"}, {"body", "pos", "size"})
        soles.append(Sole(r.text(f"{key}.body", d["body"]), r.vector(f"{key}.pos", d["pos"], 3),  # type: ignore[arg-type]
                          r.vector(f"{key}.size", d["size"], 2, positive=True)))  # type: ignore[arg-type]
    fts = []
    raw_ft = s.get("ft", [sole.body for sole in soles])
    if not isinstance(raw_ft, list) or len(raw_ft) != len(soles):
        raise r.fail("support.ft", f"must list one F/T sensor per sole ({len(soles)})")
    for i, item in enumerate(raw_ft):
        key = f"support.ft[{i}]"
        if isinstance(item, str) and "ft" in s:
            fts.append(FtMount(site=item))
        elif isinstance(item, str):  # default: a sensor at each sole body's origin
            fts.append(FtMount(body=item))
        else:
            d = r.mapping(key, item, {"body", "pos"}, {"body"})
            pos = r.vector(f"{key}.pos", d["pos"], 3) if "pos" in d else (0.0, 0.0, 0.0)
            fts.append(FtMount(body=r.text(f"{key}.body", d["body"]), pos=pos))  # type: ignore[arg-type]
    return FeetSupport(tuple(soles), tuple(fts))


def _resolve_path(path_or_name: str | Path) -> Path:
    shipped = shipped_profiles()
    if isinstance(path_or_name, str) and path_or_name in shipped:
        return shipped[path_or_name]
    path = Path(path_or_name)
    if not path.is_file():
        names = ", ".join(shipped) or "none"
        raise RobotSpecError(f"{path_or_name}: no such robot mapping file and not a shipped "
                             f"profile (shipped: {names})")
    return path


def read_robot_spec(path_or_name: str | Path) -> RobotSpec:
    """Read a robot mapping, a shipped profile name (``g1``) or a YAML path, and check its own
    keys and values; not yet against its model: :func:`heavylift.robots.checks.load_robot_spec`
    does both, and is what a program calls.

    Raises:
        RobotSpecError: one line ``FILE: KEY: why`` for any mistake in the file.
    """
    path = _resolve_path(path_or_name)
    try:
        data = read_yaml_file(path, "robot mapping file")
    except ConfigError as err:
        raise RobotSpecError(str(err)) from None
    r = _Reader(path)
    d = r.mapping("", data if data is not None else {}, _TOP,
                  {"name", "model", "trunk", "arms", "palms", "base", "support"})
    name = r.text("name", d["name"])
    if name in (".", "..") or Path(name).name != name or "/" in name or "\\" in name:
        raise r.fail("name", f"must be a single path component, got {name!r}")
    model = _model_source(r, d["model"])
    arms_raw = r.mapping("arms", d["arms"], set(SIDES), set(SIDES))
    palms_raw = r.mapping("palms", d["palms"], set(SIDES), set(SIDES))
    locked = MappingProxyType(r.values("locked", d.get("locked")))
    return RobotSpec(
        name=name,
        description=str(d.get("description") or ""),
        source=path,
        model=model,
        trunk=r.names("trunk", d["trunk"] if d["trunk"] is not None else [], allow_empty=True),
        arms=MappingProxyType({s: r.names(f"arms.{s}", arms_raw[s], allow_empty=False) for s in SIDES}),
        palms=MappingProxyType({s: _palm(r, f"palms.{s}", palms_raw[s]) for s in SIDES}),
        base=r.text("base", d["base"]),
        locked=locked,
        home=MappingProxyType(r.values("home", d.get("home"))),
        torque_limits=MappingProxyType(r.values("torque_limits", d.get("torque_limits"), positive=True)),
        support=_support(r, d["support"]),
        pickup=MappingProxyType(_pickup(r, d.get("pickup"))),
        forearms=_forearms(r, d.get("forearms")),
        legs=_legs(r, d.get("legs"), locked),
    )


def joint_type_name(jtype: int) -> str:
    """Readable MuJoCo joint type."""
    return {mujoco.mjtJoint.mjJNT_HINGE: "revolute", mujoco.mjtJoint.mjJNT_SLIDE: "prismatic",
            mujoco.mjtJoint.mjJNT_BALL: "ball", mujoco.mjtJoint.mjJNT_FREE: "free"}.get(jtype, str(jtype))
