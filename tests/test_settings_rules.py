"""heavylift.core.control.settings: a controller's settings_class rules, as the scenario reads them
(heavylift.scenario.controller_sections.section_of)."""

import dataclasses
import math
from dataclasses import dataclass

import pytest

from heavylift.core.control.settings import count_in, in_range, not_a_key, one_of, share, up_to, vector_in
from heavylift.scenario.controller_sections import section_of
from heavylift.scenario.fields import SPEC


@dataclass(frozen=True)
class Toy:
    gain: float = in_range(2.0, 0.0, 5.0, " 1/s")
    horizon: float = up_to(0.1, 1.0, " s")
    headroom: float = share(0.9)
    sides: int = count_in(8, 3, 16)
    mode: str = one_of("a", ("a", "b"))
    weights: tuple[float, ...] = vector_in((1.0, 2.0), 0.0, 10.0)
    free: float = 1.5
    margin: float = not_a_key(0.01)


def _leaves() -> dict:
    return {f.name: f.metadata[SPEC] for f in dataclasses.fields(section_of(Toy))}


def test_each_rule_accepts_its_range_and_refuses_outside_it():
    leaves = _leaves()
    cases = {"gain": ([0.0, 5.0], [-0.1, 5.1]), "horizon": ([1.0, 1e-9], [0.0, 1.1]),
             "headroom": ([1.0, 0.5], [0.0, 1.01]), "sides": ([3, 16], [2, 17]), "mode": (["b"], ["c"]),
             "weights": ([[0.0, 10.0]], [[-1.0, 1.0], [0.0, 11.0]]), "free": ([-1e9, 0.0], [math.inf, math.nan])}
    for name, (good, bad) in cases.items():
        check = leaves[name].check
        assert all(check(v) for v in good), name
        assert not any(check(v) for v in bad), name
    assert leaves["gain"].rule == "in [0, 5] 1/s" and leaves["mode"].rule == "one of a, b"
    assert leaves["weights"].length == 2 and leaves["sides"].kind is int


def test_the_section_has_the_defaults_and_gives_the_settings_back():
    section = section_of(Toy)
    assert section_of(Toy) is section  # one class per settings class
    assert "margin" not in _leaves()  # the run sets it: no key
    assert section().settings == Toy()
    assert section(gain=4.0).settings == Toy(gain=4.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        section().gain = 1.0  # type: ignore[misc]
