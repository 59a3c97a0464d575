"""The grip rule (heavylift.core.control.grip): the squeeze law N = s·m̂·g/(2μ), its ramp, its slip
response, and the arms' squeeze capacity against a brute-force search."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heavylift.core.control.grip import GRAVITY, GripRule, GripSettings, squeeze_capacity
from heavylift.exceptions import ParameterError


def test_needed_force_is_the_friction_law() -> None:
    s = GripSettings(friction=0.8, safety_factor=1.5)
    # two pads, each carrying μ·N of friction: 2·μ·N = s·m·g
    assert s.needed_force(10.0) == pytest.approx(1.5 * 10.0 * GRAVITY / (2 * 0.8), rel=1e-15)
    assert 2 * 0.8 * s.needed_force(10.0) == pytest.approx(1.5 * 10.0 * GRAVITY, rel=1e-12)
    assert s.needed_force(-3.0) == 0.0


@pytest.mark.parametrize("key, value", [("safety_factor", 1.0), ("safety_factor", math.nan), ("friction", 0.0),
                                        ("friction", math.inf), ("torque_headroom", 1.5), ("force_rate", 0.0)])
def test_settings_out_of_range_name_the_key(key: str, value: float) -> None:
    with pytest.raises(ParameterError, match=f"grasp.{key}"):
        GripSettings(**{key: value})


def test_capacity_is_the_largest_admissible_squeeze() -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        n = 7
        rest = rng.normal(0, 5, n)
        unit = rng.normal(0, 0.3, n)
        unit[rng.random(n) < 0.2] = 0.0
        limit = rng.uniform(8, 40, n)
        cap = squeeze_capacity(rest, unit, limit, 0.9)
        bound = 0.9 * limit
        if math.isinf(cap):
            assert np.all(unit == 0)
            continue
        assert cap >= 0
        if cap > 0:  # admissible: every joint within its bound, up to rounding
            assert np.all(np.abs(rest + cap * unit)[unit != 0] <= bound[unit != 0] + 1e-9)
        # and the largest: a little more breaks a bound (or a bound was already broken at 0)
        beyond = np.abs(rest + (cap + 1e-6) * unit) > bound + 1e-12
        already = np.abs(rest) > bound
        assert np.any(beyond[unit != 0]) or np.any(already[unit != 0])


def test_demand_ramps_and_settles_on_the_law() -> None:
    s = GripSettings(friction=0.5, safety_factor=1.5, initial_force=10.0, force_rate=100.0)
    rule = GripRule(s, dt=0.001)
    demands = [rule.update(8.0, closed=True) for _ in range(3000)]
    steps = np.diff([10.0, *demands])
    assert steps.max() <= 100.0 * 0.001 + 1e-12  # never faster than force_rate
    assert demands[-1] == pytest.approx(s.needed_force(8.0), rel=1e-12)
    assert rule.slips == 0


def test_an_open_grasp_does_not_learn_the_mass() -> None:
    rule = GripRule(GripSettings(initial_force=15.0), dt=0.001)
    for _ in range(500):
        rule.update(30.0, closed=False)  # a transient on the sensor before the pads are on the box
    assert rule.held_mass == 0.0 and rule.demand == 15.0


def test_a_sustained_drop_raises_the_squeeze_a_bounded_number_of_times() -> None:
    s = GripSettings(slip_fraction=0.05, slip_gain=1.25, max_slips=2, slip_persist_s=0.1)
    rule = GripRule(s, dt=0.001)
    for _ in range(1000):
        rule.update(10.0, closed=True)
    for _ in range(50):  # a 50 ms dip is not a slip
        rule.update(9.0, closed=True)
    assert rule.slips == 0
    for _ in range(1000):
        rule.update(10.0, closed=True)
    for _ in range(3):  # three sustained drops, with a recovery between them
        for _ in range(200):
            rule.update(9.0, closed=True)
        for _ in range(200):
            rule.update(10.0, closed=True)
    assert rule.slips == 2
    assert rule.factor == pytest.approx(1.5 * 1.25 ** 2, rel=1e-12)


def test_applied_force_never_exceeds_the_capacity() -> None:
    rule = GripRule(GripSettings(initial_force=50.0), dt=0.001)
    rule.update(0.0, closed=True)
    assert rule.apply(30.0) == 30.0
    assert rule.apply(math.inf) == 50.0


def test_the_bounding_joint_is_the_one_a_little_more_squeeze_breaks() -> None:
    from heavylift.core.control.grip import squeeze_bound

    rng = np.random.default_rng(11)
    for _ in range(100):
        rest, unit, bound = rng.normal(0, 3, 6), rng.normal(0, 0.3, 6), rng.uniform(8, 30, 6)
        value, joint = squeeze_bound(rest, unit, bound)
        if value == 0.0:
            continue
        assert abs(abs(rest[joint] + value * unit[joint]) - bound[joint]) < 1e-9  # it sits on its bound
        others = np.delete(np.arange(6), joint)
        assert np.all(np.abs(rest[others] + value * unit[others]) <= bound[others] + 1e-9)
    assert squeeze_bound(np.zeros(3), np.array([0.0, 1e-12, 0.0]), np.ones(3)) == (math.inf, -1)
