"""``heavylift bench``'s report: the default pick-up's figures and the same figures per shipped robot.

Tiny rounds from an early state (a few ticks each, no whole run): these tests check what the report
holds and how its figures relate, never how fast anything is.
"""

from __future__ import annotations

import math

import pytest

from heavylift.robots.checks import load_robot_spec
from heavylift.robots.spec import shipped_profiles
from heavylift.studies.benchmark import bench_report, measure_loop

ROUNDS, PER_ROUND, STATE_S = 2, 3, 0.05


@pytest.fixture(scope="module")
def report():
    return bench_report(rounds=ROUNDS, per_round=PER_ROUND, state_time_s=STATE_S, whole_run=False)


def test_every_shipped_profile_is_timed_with_the_top_level_keys(report):
    assert set(report["robots"]) == set(shipped_profiles())
    top = set(report) - {"robots", "machine"}
    for name, entry in report["robots"].items():
        assert set(entry) == top, name
        assert entry["robot"] == name
        assert entry["samples_each"] == ROUNDS * PER_ROUND


def test_each_entry_is_that_robots_own_plant(report):
    for name, entry in report["robots"].items():
        spec = load_robot_spec(shipped_profiles()[name])
        assert entry["dof"] == spec.dof == entry["model_nv"], name  # the controller's model: the mapped joints
        # the plant holds the robot's bodies and at least the plate or the box
        assert entry["plant_bodies"] > entry["model_bodies"] > 0, name


def test_the_ratios_are_of_the_medians_and_the_default_robot_is_the_top_level(report):
    for entry in [report, *report["robots"].values()]:
        bare, closed = entry["bare_step_us"]["median"], entry["closed_loop_tick_us"]["median"]
        assert bare > 0 and math.isfinite(closed)
        assert entry["ratio_closed_to_bare"] == closed / bare
        assert entry["loop_overhead_us"] == closed - bare
        for stats in (entry["bare_step_us"], entry["controller_tick_us"], entry["closed_loop_tick_us"]):
            assert stats["p10"] <= stats["median"] <= stats["p99"]
        assert entry["state_phase"] == "settle"  # 0.05 s into every pick-up
        assert entry["real_time_factor"] is None  # no whole run asked for
    default = report["robots"][report["robot"]]  # the default pick-up is its robot's own: measured once
    assert default == {k: v for k, v in report.items() if k not in ("robots", "machine")}


def test_one_robot_alone_has_no_robots_key():
    name = sorted(shipped_profiles())[0]
    from heavylift.studies.chart import robot_pickup

    pickup = robot_pickup(name)
    one = measure_loop(rounds=1, per_round=2, scenario=pickup.scenario, changes=pickup.changes,
                       state_time_s=STATE_S, whole_run=False)
    assert one["robot"] == name and "robots" not in one
    assert one["samples_each"] == 2
