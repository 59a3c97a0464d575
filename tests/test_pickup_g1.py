"""Issue 16's must-show on the Unitree G1: the shipped ``pickup_g1`` lifts its box without tipping,
the base F/T estimate (the sensor under the pelvis) within 1 % of the true mass, and no torque
command beyond the URDF's effort limits on more than 1 % of the ticks. One closed-loop run."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.analysis.metrics import summarize
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import run_scenario


@pytest.fixture(scope="module")
def g1_run():
    result = run_scenario(load_scenario("pickup_g1"))
    return result, summarize(result)


def test_pickup_g1_lifts_without_tipping_and_weighs_the_box(g1_run):
    result, summary = g1_run
    assert summary["robot"] == "g1" and summary["support"] == "plate"
    assert summary["success"] and not summary["tipped"] and not summary["rocked"]
    assert summary["object_lift_m"] > 0.10  # raised 0.06 m, then brought up to the chest
    assert abs(summary["mass_error_pct"]) < 1.0


def test_pickup_g1_torques_stay_within_the_urdf_efforts(g1_run):
    result, _ = g1_run
    tau = result.log.arrays()["tau"].astype(float)
    limit = result.scene.spec.layout().spec.torque_limits
    limits = np.array([limit[n] for n in result.scene.spec.layout().joint_names])
    beyond = (np.abs(tau) > limits * (1 + 1e-6)).any(axis=1)
    assert beyond.mean() <= 0.01
