"""scenario/changes: a program's changes are typed values, the command line's --set is read once."""

import numpy as np
import pytest

from heavylift.exceptions import ConfigError
from heavylift.scenario.changes import Change, as_changes, parse_set, parse_sets, plain
from heavylift.scenario.load import load_scenario


def test_a_set_argument_is_read_once_into_a_typed_change_that_names_it():
    change = parse_set("object.size=[0.1, 0.2, 0.3]")
    assert change == Change("object.size", [0.1, 0.2, 0.3], "--set object.size", "--set object.size=[0.1, 0.2, 0.3]")
    assert parse_set("planner.kind=bp").value == "bp" and parse_set("object.present=false").value is False


def test_a_mapping_applies_the_same_as_the_set_arguments_that_spell_it():
    tasks = [{"phase": "settle", "hold": 1.0}, {"phase": "hold", "hold": 2.0}]
    typed = load_scenario("pickup_quick", {"object.mass": 12.5, "planner.kind": "bp", "tasks": tasks})
    texts = ["object.mass=12.5", "planner.kind=bp", "tasks=[{phase: settle, hold: 1.0}, {phase: hold, hold: 2.0}]"]
    spelled = load_scenario("pickup_quick", parse_sets(texts))
    assert typed == spelled
    assert typed.object.mass == 12.5 and typed.planner.kind == "bp" and typed.tasks[1].hold == 2.0


def test_tuples_and_numpy_numbers_are_plain_data():
    assert plain((np.float64(0.1), np.int64(2), (np.bool_(True),))) == [0.1, 2, [True]]
    config = load_scenario("pickup_quick", {"object.size": (0.2, 0.3, np.float32(0.2)), "seed": np.int64(3)})
    assert config.object.size == (0.2, 0.3, pytest.approx(0.2)) and config.seed == 3 and type(config.seed) is int


def test_a_programs_mistake_names_the_key_and_an_arguments_names_the_argument():
    with pytest.raises(ConfigError, match=r"^object\.mass: must be a number, got 'heavy'$"):
        load_scenario("pickup_quick", {"object.mass": "heavy"})
    with pytest.raises(ConfigError, match=r"^--set object\.mass: object\.mass: must be a number"):
        load_scenario("pickup_quick", parse_sets(["object.mass=heavy"]))
    with pytest.raises(ConfigError, match=r"^planner\.l_z: planner\.u_z must be > planner\.l_z"):
        load_scenario("pickup_quick", {"planner.l_z": 5.0})  # a rule across fields names the change that broke it
    with pytest.raises(ConfigError, match=r"^--set planner\.l_z=5: planner\.u_z must be > planner\.l_z"):
        load_scenario("pickup_quick", ["planner.l_z=5"])


def test_the_later_of_two_changes_wins_in_order():
    changes = as_changes([Change("object.mass", 3.0), "object.mass=4"])
    assert [c.value for c in changes] == [3.0, 4]
    assert load_scenario("pickup_quick", changes).object.mass == 4.0
