"""heavylift.scenario.planners: a planner kind is one class and one registration."""

import pytest

from heavylift.core.planning.com_planners import PLANNER_CLASSES, make_planner
from heavylift.exceptions import ConfigError
from heavylift.scenario.bounds import support_front_edge
from heavylift.scenario.load import load_scenario
from heavylift.scenario.planners import PLANNER_KINDS, PLANNERS
from heavylift.scenario.schema import PlannerSection

OVERRIDES = ["planner.s_x=0.4", "planner.k_x=0.3", "planner.p=0.6", "planner.n=7", "planner.x_fixed=0.07",
             "planner.margin=0.05"]


@pytest.mark.parametrize("kind", [k for k in PLANNER_KINDS if PLANNERS[k].cls is not None])
def test_a_registration_builds_the_planner_make_planner_builds(kind):
    config = load_scenario("pickup", [f"planner.kind={kind}", *OVERRIDES])
    registration = PLANNERS[kind]
    params = {name: float(getattr(config.planner, key)) for name, key in registration.params.items()}
    assert registration.build(config.planner) == make_planner(kind, **params) == config.planner.build()
    # every registered parameter is a field of the class and a field of the planner section
    assert set(registration.params) <= set(registration.cls.__dataclass_fields__)
    assert set(registration.params.values()) <= set(PlannerSection.__dataclass_fields__)


@pytest.mark.parametrize("scenario", ["pickup", "pickup_talos"])
def test_u_x_is_the_support_front_edge_less_the_margin(scenario):
    config = load_scenario(scenario, ["planner.margin=0.05"])
    front = support_front_edge(config)
    assert config.planner.u_x == pytest.approx(front - 0.05)
    if scenario == "pickup":
        assert front == config.plate.radius
    built = config.planner.build()
    assert built is not None and built.u_x == pytest.approx(front - 0.05)


def test_a_given_u_x_is_kept():
    assert load_scenario("pickup", ["planner.u_x=0.1"]).planner.u_x == 0.1


def test_none_builds_no_planner_and_only_the_balance_planners_compensate_mass():
    assert PLANNERS["none"].build(PlannerSection(u_x=0.2)) is None
    assert {k for k, v in PLANNERS.items() if v.compensates_mass} == {"bpb", "bp"}


def test_the_schema_kinds_are_the_core_registry_plus_none():
    """One registry: the scenario's kinds (``planner.kind``, the CLI's choices) are the core's
    classes, in their order, and ``none``; each registration's class is the core's."""
    assert PLANNER_KINDS == (*PLANNER_CLASSES, "none")
    assert all(PLANNERS[kind].cls is cls for kind, cls in PLANNER_CLASSES.items())
    for kind in PLANNER_KINDS:
        assert load_scenario("pickup", [f"planner.kind={kind}"]).planner.kind == kind
    with pytest.raises(ConfigError, match="one of bpb, bp, fixed, none"):
        load_scenario("pickup", ["planner.kind=zmp"])
