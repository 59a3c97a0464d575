"""The grip from the estimate on a shipped task (docs/grasp.md): the same box, task and gains as
``pickup_weak_grasp`` — whose palm springs, their targets only 8 cm past the box faces, squeeze too
little for the 20 kg box — slip with the springs' squeeze and hold with ``grasp.squeeze: estimate``."""

from __future__ import annotations

import functools

import numpy as np

from heavylift.analysis.metrics import summarize
from heavylift.core.control.grip import GRAVITY
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import RunResult, run_scenario


@functools.cache
def weak_grasp(squeeze: str) -> RunResult:
    return run_scenario(load_scenario("pickup_weak_grasp", [f"grasp.squeeze={squeeze}"]))


def test_the_springs_squeeze_slips() -> None:
    summary = summarize(weak_grasp("springs"))
    assert not summary["success"]
    assert summary["reason"].startswith("slip")
    assert np.all(np.isnan(weak_grasp("springs").log.arrays()["squeeze"]))  # no grip rule ran


def test_the_estimated_grip_holds_the_same_box() -> None:
    result = weak_grasp("estimate")
    summary = summarize(result)
    config = result.config
    assert summary["success"], summary["reason"]
    assert summary["object_slip_m"] < 0.005
    assert abs(summary["mass_estimate_kg"] - config.object.mass) < 0.02 * config.object.mass
    log = result.log.arrays()
    demand, capacity, applied = log["squeeze"].T
    held = np.isfinite(applied)
    assert np.all(applied[held] <= np.maximum(capacity[held], 0.0) + 1e-9)  # never beyond the arms' capacity
    # at the end of the hold the squeeze is the law's: s·m̂·g/(2μ), with the estimate the rule held
    grasp = config.grasp
    end = grasp.safety_factor * float(np.max(log["mass_estimate"])) * GRAVITY / (2 * grasp.friction)
    assert demand[-1] >= end * (1 - 1e-6)
    # two pads with the plant's friction hold what the rule asked: more than the box weighs
    assert 2 * config.object.friction * applied[-1] > config.object.mass * GRAVITY
