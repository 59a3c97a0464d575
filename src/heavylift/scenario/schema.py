"""The scenario schema: the typed :class:`Scenario`, one frozen dataclass per section, whose every
field carries its default, type and valid range (a :class:`Field`), in one place. :data:`SCHEMA` is
the same tree as a mapping, derived from the dataclasses; :mod:`heavylift.scenario.load` validates a
YAML file against it and builds the :class:`Scenario`; the README's bounds table is generated from it.
Defaults the core's own classes hold (the planners, :class:`ControllerGains`, the QP's settings,
:class:`SafetySettings`) are read from them, not written again."""

from __future__ import annotations

import copy
import dataclasses
import re
from dataclasses import dataclass, field
from typing import Any

from heavylift.core.control.registry import CONTROLLERS, DEFAULT_CONTROLLER, controller_kinds
from heavylift.core.control.whole_body import ControllerGains
from heavylift.core.planning.com_planners import BpbPlanner, BpPlanner, ComPlanner, FixedPlanner, ZPlanner
from heavylift.core.safety.faults import FaultSpec
from heavylift.core.control.grip import GripSettings
from heavylift.robots.spec import shipped_profiles
from heavylift.scenario.fields import (  # re-exported: the schema's leaves
    SPEC as SPEC,
    Check as Check,
    Field as Field,
    between as between,
    gains as gains,
    leaf as leaf,
    non_negative as non_negative,
    number as number,
    positive as positive,
    up_to as up_to,
    vector as vector,
)
from heavylift.scenario.controller_sections import CONTROLLER_SECTIONS, controller_sections
from heavylift.scenario.controller_sections import QP_SOLVERS as QP_SOLVERS
from heavylift.scenario.planners import PLANNER_KINDS, is_planner_kind, planner_kind
from heavylift.scenario.safety_sections import (  # re-exported: the safety section and its parts
    SafetyAbort as SafetyAbort,
    SafetyBalance as SafetyBalance,
    SafetyEncoder as SafetyEncoder,
    SafetyFt as SafetyFt,
    SafetyLimits as SafetyLimits,
    SafetySection as SafetySection,
    SafetySlip as SafetySlip,
)
from heavylift.scenario.segments import GRIP_COMMANDS as GRIP_COMMANDS
from heavylift.scenario.segments import SEGMENT_KEYS as SEGMENT_KEYS
from heavylift.scenario.segments import TaskSpec

#: A scenario name becomes a folder name (runs/NAME-PLANNER-seedN): one path component, no more.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def _single_folder_name(name: str) -> bool:
    return bool(NAME_PATTERN.fullmatch(name)) and ".." not in name


#: the ``controller.kind`` values: the registry's (:data:`heavylift.core.control.registry.CONTROLLERS`)
CONTROLLER_KINDS = controller_kinds()



_BPBPLANNER, _BPPLANNER, _FIXEDPLANNER, _ZPLANNER = BpbPlanner(), BpPlanner(), FixedPlanner(), ZPlanner()
_GAINS = ControllerGains()
_GRIP = GripSettings()
#: what a hold squeezes with (docs/grasp.md): the palm pads, or the forearm pads a mapping names
HOLDS = ("palms", "forearms")
#: how hard: the springs alone (the task's targets past the box faces, the paper's), or a force
#: that follows the mass estimate (heavylift.core.control.grip)
SQUEEZES = ("springs", "estimate")


@dataclass(frozen=True)
class RobotSection:
    # empty: the shipped robot; robot_gripper: its Table 2 gripper variant; or an MJCF path
    model: str = leaf(Field("", str))
    mass_error_kg: float = leaf(number(0.0, lambda v: abs(v) < 20, "between -20 and 20"))
    # the robot profile (heavylift.robots): a shipped profile name or a mapping YAML path (checked at load)
    spec: str = leaf(Field("kist19", str, None,
                           f"a robot profile ({', '.join(shipped_profiles())}) or a robot mapping YAML path"))


@dataclass(frozen=True)
class PlateSection:
    radius: float = leaf(between(0.25, 0.05, 2.0, " m"))
    thickness: float = leaf(between(0.02, 0.002, 0.5, " m"))
    mass: float = leaf(between(10.0, 0.1, 1000.0, " kg"))
    rim_contacts: int = leaf(Field(48, int, lambda v: 8 <= v <= 512, "in [8, 512]"))
    friction: float = leaf(between(0.8, 0.01, 10.0))


@dataclass(frozen=True)
class ObjectSection:
    present: bool = leaf(Field(True, bool))
    mass: float = leaf(between(20.0, 0.01, 1000.0, " kg"))
    size: tuple[float, ...] = leaf(vector([0.20, 0.30, 0.20], 3, lambda v: min(v) >= 0.01 and max(v) <= 2,
                                          "all in [0.01, 2] m"))
    x: float = leaf(between(0.60, -20.0, 20.0, " m (and within the arms' reach)"))
    y: float = leaf(between(0.0, -20.0, 20.0, " m (and within the arms' reach)"))
    z: float = leaf(up_to(0.20, 5.0, " m"))
    friction: float = leaf(between(0.6, 0.01, 10.0))
    # where the mass sits, from the box centre in the box frame [m] (checked against size below)
    com_offset: tuple[float, ...] = leaf(vector([0.0, 0.0, 0.0], 3, lambda v: max(abs(x) for x in v) <= 1.0,
                                                "all in [-1, 1] m"))


@dataclass(frozen=True)
class PlannerSection:
    """The CoM planners' parameters (eqs. 1-3); the defaults are the planner classes' own."""

    kind: str = leaf(Field("bpb", str, is_planner_kind, f"one of {', '.join(PLANNER_KINDS)}"))
    # eq. 1's bound; omitted: the plate radius less planner.margin (resolved by load_scenario)
    u_x: float | None = leaf(Field(None, (int, float), lambda v: 0 < v <= 5.0, "in (0, 5] m"))
    margin: float = leaf(between(0.02, 0.0, 1.0, " m"))
    s_x: float = leaf(between(_BPBPLANNER.s_x, -5.0, 5.0, " m"))
    k_x: float = leaf(up_to(_BPBPLANNER.k_x, 5.0, " m"))
    p: float = leaf(up_to(_BPPLANNER.p, 10.0))
    n: float = leaf(up_to(_BPPLANNER.n, 1000.0))
    x_fixed: float = leaf(between(_FIXEDPLANNER.x, -5.0, 5.0, " m"))
    u_z: float = leaf(between(_ZPLANNER.u_z, -5.0, 5.0, " m"))
    l_z: float = leaf(between(_ZPLANNER.l_z, -5.0, 5.0, " m"))
    s_z: float = leaf(between(_ZPLANNER.s_z, -5.0, 5.0, " m"))
    k_z: float = leaf(up_to(_ZPLANNER.k_z, 5.0, " m"))
    tau: float = leaf(between(0.5, 0.0, 60.0, " s"))
    mass_compensation: bool = leaf(Field(True, bool))
    # eq. 4 in y with the estimated load CoM y: the total CoM over the support centre (issue 19)
    y_compensation: bool = leaf(Field(False, bool))

    @property
    def bound(self) -> float:
        """u_x of eq. 1 [m], resolved by :func:`heavylift.scenario.load.load_scenario`."""
        assert self.u_x is not None, "planner.u_x is resolved at load"
        return float(self.u_x)

    def build(self) -> ComPlanner | None:
        """The CoM planner of ``kind`` (None for ``none``): its registered class and parameters
        (:func:`heavylift.scenario.planners.planner_kind`)."""
        return planner_kind(self.kind).build(self)


@dataclass(frozen=True)
class EstimatorSection:
    cutoff_hz: float = leaf(up_to(2.0, 500.0, " Hz (and below half the control rate)"))
    tare_s: float = leaf(up_to(1.0, 60.0, " s"))
    # eq. 4 (x) with the estimated load CoM instead of the palms' midpoint (issue 19)
    load_com: bool = leaf(Field(False, bool))
    # the controller's mass from the momentum-corrected load estimator, not F_z alone (issue 19)
    momentum: bool = leaf(Field(False, bool))


@dataclass(frozen=True)
class SensorSection:
    ft_noise_std: float = leaf(between(0.0, 0.0, 1000.0, " N"))
    ft_bias_z: float = leaf(between(0.0, -10000.0, 10000.0, " N"))


@dataclass(frozen=True)
class ControllerSection:
    """Eq. 8's gains (defaults: :class:`ControllerGains`), the kind, and (in the class the scenario
    uses, :data:`ControllerSections`) each registered controller's own section, ``controller.KIND``,
    derived from its ``settings_class`` (:func:`heavylift.scenario.controller_sections.section_of`)."""

    hand_stiffness: tuple[float, ...] = leaf(gains(list(_GAINS.hand_stiffness), 1e6))
    hand_damping: tuple[float, ...] = leaf(gains(list(_GAINS.hand_damping), 1e5))
    com_stiffness: tuple[float, ...] = leaf(gains(list(_GAINS.com_stiffness), 1e6))
    com_damping: tuple[float, ...] = leaf(gains(list(_GAINS.com_damping), 1e5))
    joint_damping: float = leaf(between(_GAINS.joint_damping, 0.0, 1000.0, " N·m·s/rad"))
    posture_stiffness: float = leaf(between(_GAINS.posture_stiffness, 0.0, 1e4, " N·m/rad"))
    feedforward_ramp_s: float = leaf(between(1.0, 0.0, 60.0, " s"))
    # eq. 8's feed-forward ε·g_obj split between the palms by the lever rule (issue 19)
    lever_split: bool = leaf(Field(True, bool))
    # jt: eq. 8 (the paper); qp: the constrained QP whole-body controller (heavylift.core.control.qp.controller)
    kind: str = leaf(Field(DEFAULT_CONTROLLER, str, lambda v: v in CONTROLLERS,
                           f"one of {', '.join(CONTROLLER_KINDS)}"))

    @property
    def gains(self) -> ControllerGains:
        """Eq. 8's stiffness and damping."""
        return ControllerGains(**{f.name: getattr(self, f.name) for f in dataclasses.fields(ControllerGains)})

    def settings_of(self, kind: str) -> Any:
        """The settings of controller ``kind`` (an instance of its registered ``settings_class``), or
        None for a controller without a section of its own."""
        if getattr(CONTROLLERS[kind], "settings_class", None) is None:
            return None
        return getattr(self, kind).settings


def _controller_class(sections: dict[str, type]) -> type[ControllerSection]:
    """The controller section with one field per controller that has settings (its ``controller.KIND.*``)."""
    # named as the module attribute that holds it (ControllerSections), so that pickle (a sweep's
    # or compare's worker processes) finds the class of a scenario's section by name
    return dataclasses.make_dataclass(
        "ControllerSections", [(kind, Any, field(default_factory=section)) for kind, section in sections.items()],
        bases=(ControllerSection,), frozen=True,
        namespace={"__doc__": ControllerSection.__doc__, "__module__": __name__})


#: The controller section the scenario uses, read from the registry when the schema is built (and
#: again by :func:`sync_controller_sections` when the registry changed since).
ControllerSections: type[ControllerSection] = _controller_class(CONTROLLER_SECTIONS)


@dataclass(frozen=True)
class GraspSection:
    """How the box is held (docs/grasp.md): with which pads, and how hard (:class:`GripSettings`)."""

    hold: str = leaf(Field("palms", str, lambda v: v in HOLDS, f"one of {', '.join(HOLDS)}"))
    squeeze: str = leaf(Field("springs", str, lambda v: v in SQUEEZES, f"one of {', '.join(SQUEEZES)}"))
    friction: float = leaf(between(_GRIP.friction, 0.01, 10.0))  # μ the grip assumes, not the plant's
    safety_factor: float = leaf(number(_GRIP.safety_factor, lambda v: 1 < v <= 20, "in (1, 20]"))
    initial_force: float = leaf(between(_GRIP.initial_force, 0.0, 5000.0, " N"))
    force_rate: float = leaf(number(_GRIP.force_rate, lambda v: 0 < v <= 1e6, "in (0, 1e6] N/s"))
    slip_fraction: float = leaf(number(_GRIP.slip_fraction, lambda v: 0 < v < 1, "in (0, 1)"))
    slip_gain: float = leaf(between(_GRIP.slip_gain, 1.0, 10.0))
    max_slips: int = leaf(Field(_GRIP.max_slips, int, lambda v: 0 <= v <= 20, "in [0, 20]"))
    slip_persist_s: float = leaf(between(_GRIP.slip_persist_s, 0.0, 10.0, " s"))
    torque_headroom: float = leaf(number(_GRIP.torque_headroom, lambda v: 0 < v <= 1, "in (0, 1]"))
    contact_band: float = leaf(number(_GRIP.contact_band, lambda v: 0 < v <= 0.5, "in (0, 0.5] m"))

    @property
    def settings(self) -> GripSettings:
        """The grip rule's parameters."""
        return GripSettings(**{f.name: getattr(self, f.name) for f in dataclasses.fields(GripSettings)})


@dataclass(frozen=True)
class SimulationSection:
    timestep: float = leaf(between(0.001, 0.0001, 0.005, " s"))
    log_every: int = leaf(Field(1, int, lambda v: 1 <= v <= 1000, "in [1, 1000]"))


@dataclass(frozen=True)
class FrictionSection:
    """Joint friction of the plant and the controller's compensator (heavylift.core.control.friction)."""

    enabled: bool = leaf(Field(False, bool))
    static_pct: float = leaf(number(3.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"))
    coulomb_pct: float = leaf(number(2.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"))
    viscous_pct: float = leaf(number(1.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit per rad/s"))
    stribeck_velocity: float = leaf(positive(0.02))


@dataclass(frozen=True)
class FrictionCompensationSection:
    enabled: bool = leaf(Field(False, bool))
    scale: float = leaf(number(0.9, lambda v: 0 <= v <= 1, "in [0, 1]"))
    velocity_band: float = leaf(positive(0.005))
    torque_band: float = leaf(positive(0.1))
    viscous: bool = leaf(Field(True, bool))


@dataclass(frozen=True)
class SuccessSection:
    target_tolerance_m: float = leaf(up_to(0.05, 1.0, " m"))  # the object's centre this close to its last lift target
    # an optional extra rule (0: none): the object rose this much
    min_lift_m: float = leaf(between(0.0, 0.0, 5.0, " m"))
    max_tilt_deg: float = leaf(up_to(2.0, 90.0, " deg"))
    max_rim_lift_mm: float = leaf(up_to(1.0, 100.0, " mm"))  # the plate's rim left the floor by more: "rocked"


@dataclass(frozen=True)
class Scenario:
    """A resolved, validated scenario: built once by :func:`heavylift.scenario.load.load_scenario`.

    Every field's default, type and range is its :class:`Field` (``dataclasses.fields(...)[i].metadata``);
    :data:`SCHEMA` is the same tree as a mapping, derived from these classes.
    """

    name: str = leaf(Field("pickup", str, _single_folder_name,
                           "a single folder name: 1-64 letters, digits, '.', '_' or '-' (no '/', no '..')"))
    description: str = leaf(Field("", str))
    seed: int = leaf(Field(0, int, lambda v: 0 <= v < 2**32, "in [0, 2**32)"))
    robot: RobotSection = field(default_factory=RobotSection)
    plate: PlateSection = field(default_factory=PlateSection)
    object: ObjectSection = field(default_factory=ObjectSection)
    planner: PlannerSection = field(default_factory=PlannerSection)
    estimator: EstimatorSection = field(default_factory=EstimatorSection)
    sensor: SensorSection = field(default_factory=SensorSection)
    controller: ControllerSection = field(default_factory=ControllerSections)
    grasp: GraspSection = field(default_factory=GraspSection)
    simulation: SimulationSection = field(default_factory=SimulationSection)
    friction: FrictionSection = field(default_factory=FrictionSection)
    friction_compensation: FrictionCompensationSection = field(default_factory=FrictionCompensationSection)
    success: SuccessSection = field(default_factory=SuccessSection)
    # the task list (heavylift.core.planning.sequencer's segments): TaskSpec entries, checked by scenario.load
    tasks: tuple[TaskSpec, ...] = leaf(Field([], list))
    # the safety layer between controller and actuators (heavylift.core.safety)
    safety: SafetySection = field(default_factory=SafetySection)
    # sensor faults injected into the plant (heavylift.core.safety.faults): FaultSpec entries, checked by scenario.load
    faults: tuple[FaultSpec, ...] = leaf(Field([], list))
    source: str = leaf(Field("", str))  # filled in by load_scenario: where the scenario came from

    def to_dict(self) -> dict[str, Any]:
        """The scenario as plain YAML data (lists, mappings), in field order: what ``config.yaml`` holds."""
        return _plain(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> Scenario:
        """From a complete, validated mapping (:func:`heavylift.scenario.load.load_scenario`'s)."""
        return _typed(cls, data)

    def with_changes(self, **sections: Any) -> Scenario:
        """A copy with ``section={key: value}`` changes (e.g. ``object={"mass": 30.0}``) or whole fields replaced.

        ``tasks`` and ``faults`` take :class:`TaskSpec`/:class:`FaultSpec` entries or mappings of their
        keys. Not validated: for studies and tests that vary a field of a loaded scenario.
        """
        changes: dict[str, Any] = {}
        for key, value in sections.items():
            current = getattr(self, key)
            if key in _ENTRIES:
                changes[key] = _entries(key, value)
            elif dataclasses.is_dataclass(current) and isinstance(value, dict):
                changes[key] = dataclasses.replace(current, **{  # type: ignore[type-var]
                    k: tuple(v) if isinstance(v, list) else v for k, v in value.items()})
            else:
                changes[key] = tuple(value) if isinstance(value, list) else value
        return dataclasses.replace(self, **changes)


#: The list fields whose entries are typed, and their types.
_ENTRIES: dict[str, type[TaskSpec] | type[FaultSpec]] = {"tasks": TaskSpec, "faults": FaultSpec}


def _entries(key: str, values: Any) -> tuple[Any, ...]:
    """A ``tasks`` or ``faults`` list as typed entries (mappings converted, entries kept)."""
    kind = _ENTRIES[key]
    return tuple(kind.from_dict(v) if isinstance(v, dict) else v for v in values)


def _plain(value: Any) -> Any:
    if isinstance(value, (TaskSpec, FaultSpec)):
        return value.to_dict()
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {k: _plain(v) for k, v in value.items()}
    return value


def _typed(cls: type[Any], data: dict[str, Any]) -> Any:
    values: dict[str, Any] = {}
    for f in dataclasses.fields(cls):
        value = data[f.name]
        if f.name in _ENTRIES and cls is Scenario:
            values[f.name] = _entries(f.name, copy.deepcopy(value))
        elif SPEC in f.metadata:
            values[f.name] = tuple(copy.deepcopy(value)) if isinstance(value, list) else value
        else:
            values[f.name] = _typed(f.default_factory, value)  # type: ignore[arg-type]
    return cls(**values)


def _schema_of(cls: type[Any]) -> dict[str, Any]:
    return {f.name: f.metadata[SPEC] if SPEC in f.metadata else _schema_of(f.default_factory)  # type: ignore[arg-type]
            for f in dataclasses.fields(cls)}


#: Every field of a scenario, as a tree of :class:`Field` (derived from :class:`Scenario`).
SCHEMA: dict[str, Any] = _schema_of(Scenario)

_EQ8_KEYS = frozenset(f.name for f in dataclasses.fields(ControllerSection))


def sync_controller_sections() -> None:
    """Follow the controller registry: when a controller with settings was registered (or removed)
    after the schema was built (a plugin, a test's toy), rebuild the ``controller`` section and
    its :data:`SCHEMA` subtree (in place) so its ``controller.KIND.*`` keys load and validate.
    :func:`heavylift.scenario.load.load_scenario` calls it first; a bare ``Scenario()`` keeps the
    section of import time."""
    global ControllerSections
    live = controller_sections()
    built = {f.name: f.default_factory for f in dataclasses.fields(ControllerSections) if f.name not in _EQ8_KEYS}
    if live == built:
        return
    ControllerSections = _controller_class(live)
    Scenario.__dataclass_fields__["controller"].default_factory = ControllerSections
    SCHEMA["controller"] = _schema_of(ControllerSections)

