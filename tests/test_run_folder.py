"""scenario/run_folder: a run folder's config.yaml read back as a typed Scenario."""

import dataclasses

import pytest
import yaml

from heavylift.exceptions import ConfigError, RunFolderError
from heavylift.robots.layout import robot_layout
from heavylift.scenario.load import load_scenario
from heavylift.scenario.run_folder import CONFIG_FILE, read_run_scenario, run_layout


def _write_run_config(folder, scenario):
    (folder / CONFIG_FILE).write_text(yaml.safe_dump(scenario.to_dict(), sort_keys=False), encoding="utf-8")


@pytest.mark.parametrize("name, changes", [("pickup_quick", {}), ("pickup", {"robot.spec": "g1", "object.mass": 1.5}),
                                           ("circle", {})])
def test_a_written_config_reads_back_as_the_same_scenario(tmp_path, name, changes):
    ran = load_scenario(name, changes)
    _write_run_config(tmp_path, ran)
    back = read_run_scenario(tmp_path)
    assert back.source == str(tmp_path / CONFIG_FILE)
    assert dataclasses.replace(back, source=ran.source) == ran  # every field, u_x resolved, tasks typed
    assert back.planner.u_x == ran.planner.u_x and back.tasks[0].hold == ran.tasks[0].hold


def test_a_folder_without_its_config_is_one_line_naming_it(tmp_path):
    with pytest.raises(RunFolderError, match=r"not a run folder \(needs config.yaml\)"):
        read_run_scenario(tmp_path)


def test_a_broken_config_names_its_file_and_key(tmp_path):
    (tmp_path / CONFIG_FILE).write_text("object: {mass: heavy}\n", encoding="utf-8")
    with pytest.raises(ConfigError, match=r"config.yaml: object.mass: must be a number"):
        read_run_scenario(tmp_path)


def test_the_run_layout_is_the_scenarios_robot(tmp_path):
    assert run_layout(tmp_path).name == "kist19"  # no config.yaml: a folder from before robot.spec
    _write_run_config(tmp_path, load_scenario("pickup_g1"))
    assert run_layout(tmp_path).joint_names == robot_layout("g1").joint_names
