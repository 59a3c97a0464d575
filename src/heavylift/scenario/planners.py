"""The CoM planner kinds a scenario may name (``planner.kind``): one registration each.

A kind is a class of :mod:`heavylift.core.planning` and the ``planner.*`` fields that feed its
parameters; :data:`PLANNERS` is the only place that maps the one to the other (the run's factory,
the plots and the CLI's choices all read it). A new kind: its class in the core, its parameters'
fields (with bounds) in :class:`heavylift.scenario.schema.PlannerSection`, one line here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from heavylift.core.planning import BpbPlanner, BpPlanner, ComPlanner, FixedPlanner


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


#: Every planner kind, by its ``planner.kind`` name.
PLANNERS: dict[str, PlannerKind] = {
    "bpb": PlannerKind(BpbPlanner, {"u_x": "u_x", "s_x": "s_x", "k_x": "k_x"}, compensates_mass=True),
    "bp": PlannerKind(BpPlanner, {"u_x": "u_x", "p": "p", "n": "n"}, compensates_mass=True),
    "fixed": PlannerKind(FixedPlanner, {"x": "x_fixed"}),
    "none": PlannerKind(None, {}),
}

PLANNER_KINDS: tuple[str, ...] = tuple(PLANNERS)
