"""sim/runner.RunResult.robot: the robot is resolved once per run (when its scene is built) and
what is read of the run afterwards (analysis/metrics.summarize) takes it from there."""

import pytest
import yaml

from bad_inputs import TINY
from heavylift.analysis.metrics import summarize
from heavylift.robots.layout import robot_layout
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import run_scenario


@pytest.fixture(scope="module")
def g1_run(tmp_path_factory):
    path = tmp_path_factory.mktemp("tiny") / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY), encoding="utf-8")
    # G1 with its own pick-up's box, plate and reach (its profile), the tiny run's settle and approach only
    config = load_scenario(path, {"robot.spec": "g1", "tasks": TINY["tasks"], "estimator.tare_s": 0.1})
    return run_scenario(config)


def test_the_run_carries_the_robot_its_scene_was_built_from(g1_run):
    assert g1_run.robot is g1_run.scene.spec.layout()
    assert g1_run.robot.joint_names == robot_layout("g1").joint_names
    assert g1_run.robot.name == "g1"


def test_the_summary_reads_the_runs_robot_not_its_name_again(g1_run, monkeypatch):
    import heavylift.analysis.friction_metrics as friction
    import heavylift.sim.factories as factories

    def no_more(*_: object) -> None:
        raise AssertionError("the robot was resolved again from its name after the run")

    monkeypatch.setattr(factories, "robot_of", no_more)
    monkeypatch.setattr(friction, "robot_of_config", no_more)
    summary = summarize(g1_run)
    assert summary["robot"] == "g1" and summary["support"] == g1_run.robot.support.kind
