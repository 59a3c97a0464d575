"""The load estimator replayed on a simulated lift (heavylift.analysis.load_eval), judged against the plant."""

import dataclasses

import numpy as np
import pytest

from heavylift.analysis.load_eval import evaluate_load, lift_off_index, true_load_com
from heavylift.analysis.metrics import grip_offset
from heavylift.exceptions import ConfigError, ParameterError
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import run_scenario
from heavylift.sim.scene import ObjectSpec, SceneSpec, build_scene, scene_xml


@pytest.fixture(scope="module")
def quick_offset():
    """pickup_offset (20 kg, the mass 0.08 m towards the left palm) with a short final hold."""
    config = load_scenario("pickup_offset")
    config = config.with_changes(tasks=[*config.tasks[:-1], dataclasses.replace(config.tasks[-1], hold=1.0)])
    log = run_scenario(config).log
    return config, {**log.arrays(), "phases": np.array(log.phases)}


def test_estimate_converges_to_the_true_mass_and_com_and_beats_the_static_formula(quick_offset):
    config, log = quick_offset
    result = evaluate_load(log, config)
    assert result["lift_off_s"] > 8.0  # after the grasp, once the support carries nothing
    assert result["mass_error_settled_max_pct"] < 1.0
    assert result["load_com_error_settled_max_m"] < 0.01
    # during the lift's moves, the robot's and the box's accelerations, load to the static formula
    assert result["mass_error_lift_max_pct"] < 3.0
    assert result["mass_error_settled_max_pct"] < 0.5 * result["static_mass_error_settled_max_pct"]
    # the mass sits 8 cm towards the left palm, not at the palms' midpoint (y ~ 0)
    assert result["load_com_true_m"][1] == pytest.approx(0.08, abs=0.01)
    assert result["load_com_error_m"] < 0.01


def test_truth_is_the_offset_carried_by_the_box_pose(quick_offset):
    config, log = quick_offset
    truth = true_load_com(log, config)
    assert np.allclose(truth[0], log["object_pos"][0] + np.array([0.0, 0.08, 0.0]), atol=1e-3)
    lift = lift_off_index(log, config)
    assert lift is not None and log["object_pos"][lift, 2] > log["object_pos"][0, 2]


def test_com_offset_places_the_inertia_and_zero_keeps_the_scene_text():
    assert 'pos="0 0 0" mass="20"' in scene_xml(SceneSpec())
    scene = build_scene(SceneSpec(object=ObjectSpec(com_offset=(0.01, 0.08, -0.02))))
    assert np.allclose(scene.model.body_ipos[scene.object_body], (0.01, 0.08, -0.02))
    with pytest.raises(ParameterError, match=r"com_offset\.y"):
        ObjectSpec(com_offset=(0.0, 0.2, 0.0))  # outside the 0.30 m wide box


def test_a_com_offset_outside_the_box_is_a_config_error():
    with pytest.raises(ConfigError, match=r"object\.com_offset y"):
        load_scenario("pickup", ["object.com_offset=[0.0, 0.16, 0.0]"])


def test_grip_offset_of_the_shipped_scenarios():
    assert np.array_equal(grip_offset(load_scenario("pickup")), np.zeros(3))
    assert np.allclose(grip_offset(load_scenario("pickup_offset_long")), (-0.10, 0.0, 0.0))


def test_load_eval_names_a_folder_that_is_not_a_run(tmp_path, capsys):
    from heavylift.cli.main import main

    assert main(["load-eval", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(tmp_path) in err[0] and "not a run folder" in err[0]
