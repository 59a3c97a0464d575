"""The CoM planner kinds a scenario may name (``planner.kind``), derived from the core's registry.

A kind is a class of :data:`heavylift.core.planning.com_planners.PLANNER_CLASSES` and the ``planner.*`` fields
that feed its parameters: a parameter's field has the parameter's name (:data:`FIELD_RENAMES` the
one exception), so :data:`PLANNERS` is built from the registry, plus ``none`` (no CoM task). The
run's factory, the plots, the schema's ``planner.kind`` values and the CLI's choices all read it.
A new kind: its class and its registry entry in the core, its parameters' fields (with bounds) in
:class:`heavylift.scenario.schema.PlannerSection`; nothing here.
"""

from __future__ import annotations

from dataclasses import dataclass, fields
from typing import Any, Mapping

from heavylift.core.planning.com_planners import PLANNER_CLASSES, BpbPlanner, BpPlanner, ComPlanner, FixedPlanner


@dataclass(frozen=True)
class PlannerKind:
    """One ``planner.kind``: the core class (None: no planner) and, per class parameter, its ``planner.*`` field.

    ``compensates_mass``: eq. 4's mass compensation (``planner.mass_compensation``) applies to it.
    """

    cls: type[BpbPlanner] | type[BpPlanner] | type[FixedPlanner] | None
    params: Mapping[str, str]
    compensates_mass: bool = False

    def build(self, section: Any) -> ComPlanner | None:
        """The planner from a :class:`~heavylift.scenario.schema.PlannerSection` (``u_x`` resolved) [m]."""
        if self.cls is None:
            return None
        return self.cls(**{name: float(getattr(section, key)) for name, key in self.params.items()})


#: (kind, class parameter) → its ``planner.*`` field, where the two names differ
FIELD_RENAMES: dict[tuple[str, str], str] = {("fixed", "x"): "x_fixed"}

#: the kind that builds no planner: no CoM task at all
NO_PLANNER = "none"

def _kind_of(kind: str, cls: Any) -> PlannerKind:
    """The :class:`PlannerKind` of a registered class: each parameter fed by the ``planner.*`` field of its name."""
    return PlannerKind(cls, {f.name: FIELD_RENAMES.get((kind, f.name), f.name) for f in fields(cls)},
                       compensates_mass=cls.targets_total_com)


#: Every planner kind, by its ``planner.kind`` name: the core's registry, then ``none``.
PLANNERS: dict[str, PlannerKind] = {
    **{kind: _kind_of(kind, cls) for kind, cls in PLANNER_CLASSES.items()},
    NO_PLANNER: PlannerKind(None, {}),
}

PLANNER_KINDS: tuple[str, ...] = tuple(PLANNERS)


def is_planner_kind(kind: Any) -> bool:
    """Whether ``kind`` names a registered planner (read when asked: a class registered later counts) or ``none``."""
    return kind == NO_PLANNER or kind in PLANNER_CLASSES


def planner_kind(kind: str) -> PlannerKind:
    """The :class:`PlannerKind` of ``planner.kind``, from the core's registry as it is now."""
    if kind not in PLANNERS or (kind != NO_PLANNER and PLANNERS[kind].cls is not PLANNER_CLASSES[kind]):
        return _kind_of(kind, PLANNER_CLASSES[kind])
    return PLANNERS[kind]
