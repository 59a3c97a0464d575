"""``heavylift compare --robot NAME|FILE.yaml``: the same robot swap as ``run`` and ``chart``
(:func:`heavylift.cli.commands.run.robot_scenario`), checked on the resolved configs, no run."""

from __future__ import annotations

import argparse
from pathlib import Path

import pytest

from heavylift.cli.commands.compare import compare_configs, default_compare_dir
from heavylift.cli.commands.run import robot_change, robot_scenario
from heavylift.cli.main import main
from heavylift.exceptions import ConfigError
from heavylift.scenario.load import load_scenario


def _args(scenario: str, robot: str | None, controllers: str | None = "jt,qp") -> argparse.Namespace:
    return argparse.Namespace(scenario=scenario, robot=robot, planners="bpb", controllers=controllers,
                              overrides=[], seed=None)


def test_the_pickup_on_a_robot_with_its_own_is_that_robots_pickup():
    planners, configs, swapped = compare_configs(_args("pickup", "talos"))
    assert planners == ["jt", "qp"] and swapped is None
    own = load_scenario("pickup_talos")
    for kind, config in configs.items():
        assert config.name == "pickup_talos" and config.controller.kind == kind
        assert config.robot.spec == "talos"
        # the robot's own box and tasks, not Table 1's (a 20 kg box at 0.60 m)
        assert config.object.mass == own.object.mass and config.object.x == own.object.x
        assert config.tasks == own.tasks
    assert default_compare_dir(configs["jt"], ["jt", "qp"], swapped) == Path("runs/compare-pickup_talos")


@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_the_circle_on_a_robot_with_its_own_is_that_robots_circle(robot):
    planners, configs, swapped = compare_configs(_args("circle", robot))
    assert planners == ["jt", "qp"] and swapped is None
    own = load_scenario(f"circle_{robot}")
    for kind, config in configs.items():
        assert config.name == f"circle_{robot}" and config.controller.kind == kind
        assert config.robot.spec == robot and config.tasks == own.tasks
    assert configs["jt"].tasks != load_scenario("circle").tasks  # not kist19's circle
    assert default_compare_dir(configs["jt"], ["jt", "qp"], swapped) == Path(f"runs/compare-circle_{robot}")
    assert robot_scenario("circle", robot) == (f"circle_{robot}", ())


def test_another_scenario_runs_with_the_robot_spec():
    # kist19 has no circle_kist19: the circle itself, with the spec (as before circle_NAME existed)
    assert robot_scenario("circle", "kist19") == ("circle", (robot_change("kist19"),))
    planners, configs, swapped = compare_configs(_args("pickup_quick", "g1"))
    assert swapped == "g1"
    assert {c.name for c in configs.values()} == {"pickup_quick"}
    assert {c.robot.spec for c in configs.values()} == {"g1"}
    # the folder names the robot, so it does not replace the kist19 comparison
    assert default_compare_dir(configs["jt"], ["jt", "qp"], swapped) == Path("runs/compare-pickup_quick-g1")
    assert default_compare_dir(load_scenario("circle"), [None]) == Path("runs/compare-circle")


def test_a_mapping_file_is_a_robot_spec(tmp_path):
    from heavylift.robots.spec import shipped_profiles

    mapping = tmp_path / "mine.yaml"
    mapping.write_text(shipped_profiles()["g1"].read_text())
    scenario, overrides = robot_scenario("pickup", str(mapping))
    assert (scenario, overrides) == ("pickup", (robot_change(str(mapping)),))  # no pickup_mine.yaml shipped
    assert robot_scenario("pickup", None) == ("pickup", ())


@pytest.mark.parametrize("robot", ["nosuch", "nosuch.yaml", ""])
def test_a_bad_robot_is_one_line_naming_the_argument_and_exit_2(robot, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ConfigError, match=r"^--robot"):
        robot_scenario("circle", robot)
    code = main(["compare", "pickup", "--robot", robot, "--controllers", "jt,qp"])
    err = capsys.readouterr().err.strip()
    assert code == 2
    assert "\n" not in err and "--robot" in err and "Traceback" not in err
    assert not list(tmp_path.iterdir())  # nothing written
