"""heavylift.scenario.fields: the schema's leaves (default, type, range check and its wording)."""

import dataclasses

import pytest

from heavylift.scenario.fields import SPEC, Field, between, gains, leaf, non_negative, positive, up_to, vector
from heavylift.scenario.load import _check_leaf
from heavylift.scenario.schema import SCHEMA, Scenario


def _leaves(tree, prefix=""):
    for key, value in tree.items():
        if isinstance(value, dict):
            yield from _leaves(value, f"{prefix}{key}.")
        else:
            yield f"{prefix}{key}", value


LEAVES = dict(_leaves(SCHEMA))


def test_the_schema_has_its_leaves():
    assert len(LEAVES) > 100 and all(isinstance(spec, Field) for spec in LEAVES.values())


@pytest.mark.parametrize("key", sorted(LEAVES))
def test_every_default_passes_its_own_check(key):
    spec = LEAVES[key]
    if spec.default is None:  # planner.u_x: resolved at load from the support
        assert key == "planner.u_x"
        return
    assert _check_leaf("schema", key, spec, spec.default) == spec.default
    if spec.check is not None:
        assert spec.rule, f"{key} has a check but no wording for it"


def test_the_range_helpers_reject_what_their_wording_excludes():
    assert up_to(1.0, 5.0).check(5.0) and not up_to(1.0, 5.0).check(0.0) and not up_to(1.0, 5.0).check(5.01)
    assert between(0.0, -1.0, 1.0).check(-1.0) and not between(0.0, -1.0, 1.0).check(1.5)
    assert positive(1.0).rule == "> 0" and not positive(1.0).check(0.0)
    assert non_negative(0.0).check(0.0) and not non_negative(0.0).check(-1e-12)
    g = gains([1.0, 2.0], 10.0)
    assert g.length == 2 and g.check([0.0, 10.0]) and not g.check([0.0, 10.5]) and g.rule == "all in [0, 10]"
    assert vector([1, 2, 3], 3).default == [1.0, 2.0, 3.0]


def test_a_leaf_is_a_frozen_dataclass_field_carrying_its_spec():
    spec = vector([0.1, 0.2], 2)

    @dataclasses.dataclass(frozen=True)
    class Section:
        v: tuple[float, ...] = leaf(spec)

    (f,) = dataclasses.fields(Section)
    assert f.metadata[SPEC] is spec and Section().v == (0.1, 0.2)  # a list default frozen to a tuple


def test_every_scenario_field_default_is_its_leafs_default():
    plain = Scenario().to_dict()
    for key, spec in LEAVES.items():
        value = plain
        for part in key.split("."):
            value = value[part]
        assert value == spec.default, key
