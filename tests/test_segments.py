"""heavylift.scenario.segments: the task list's entries typed once at load, written back as given."""

import dataclasses

import pytest
import yaml

from heavylift.core.safety.faults import FaultSpec, resolve_faults
from heavylift.exceptions import ConfigError
from heavylift.io.safe_yaml import read_yaml_file
from heavylift.robots import load_robot_spec
from heavylift.scenario.load import load_scenario, shipped_scenarios
from heavylift.scenario.segments import CircleSpec, TaskSpec
from heavylift.sim.factories import build_segments
from kist19_names import JOINT_NAMES


@pytest.mark.parametrize("name", sorted(shipped_scenarios()))
def test_every_shipped_task_list_is_typed_and_written_back_as_the_file_holds_it(name):
    config = load_scenario(name)
    raw = read_yaml_file(shipped_scenarios()[name], "scenario file")
    written = raw.get("tasks")
    if written is None:  # a robot's pick-up under its own name: the tasks are its profile's (pickup:)
        written = read_yaml_file(load_robot_spec(raw["robot"]["spec"]).source, "robot mapping")["pickup"]["tasks"]
    assert all(isinstance(task, TaskSpec) for task in config.tasks)
    assert [task.to_dict() for task in config.tasks] == written
    # key order too: config.yaml keeps the file's order
    assert [list(task.to_dict()) for task in config.tasks] == [list(t) for t in written]


def test_a_task_reads_its_keys_as_attributes():
    task = TaskSpec.from_dict({"phase": "lift", "raise": 0.1, "move": 2, "frame": "object", "left": [0, 0.1, 0]})
    assert task.raise_ == 0.1 and task.move == 2 and task.hold == 0.0 and task.frame == "object"
    assert task.left == (0, 0.1, 0) and task.right is None and task.moves and task.target("left") == task.left
    assert not TaskSpec("hold", hold=1.0).moves


def test_a_changed_task_writes_its_new_field_after_the_given_ones():
    task = TaskSpec.from_dict({"phase": "hold", "hold": 1})
    assert dataclasses.replace(task, hold=3.0).to_dict() == {"phase": "hold", "hold": 3.0}
    assert list(dataclasses.replace(task, grip="close").to_dict()) == ["phase", "hold", "grip"]
    assert TaskSpec("settle").to_dict() == {"phase": "settle"}  # defaults are not written


def test_a_circle_keeps_its_ramp_optional_and_its_key_order():
    data = {"z": 0.6, "x": 0.5, "diameter": 0.5, "period": 6, "turns": 1, "y": 0.2}
    circle = CircleSpec.from_dict(data)
    assert circle.ramp == 0.0 and circle.to_dict() == data and list(circle.to_dict()) == list(data)


def test_with_changes_takes_mappings_and_entries_and_they_drive_the_segments():
    config = load_scenario("pickup")
    start = {"left": [0.3, 0.2, 0.45], "right": [0.3, -0.2, 0.45]}
    varied = config.with_changes(tasks=[config.tasks[0], {"phase": "reach", "left": [0.4, 0.2, 0.5], "move": 1.0}])
    assert all(isinstance(t, TaskSpec) for t in varied.tasks)
    segments = build_segments(varied, start)
    assert segments[1].left == (0.4, 0.2, 0.5) and segments[1].right == (0.3, -0.2, 0.45) and segments[1].move == 1.0


def test_a_circle_lacking_a_key_is_one_line_at_load():
    with pytest.raises(ConfigError, match=r"--set tasks: tasks\[1\]\.circle lacks y"):
        load_scenario("circle", ["tasks=[{phase: s, hold: 2}, "
                                 "{phase: c, circle: {x: 0.5, z: 0.6, diameter: 0.5, period: 6, turns: 1}}]"])


def test_fault_entries_are_typed_and_written_back():
    entries = ("[{sensor: ft, kind: dropout, start: [10, 12.5], duration: 0.5}, "
               "{kind: nan, sensor: encoder, joint: 3, start: 20}]")
    config = load_scenario("pickup", [f"faults={entries}"])
    assert all(isinstance(f, FaultSpec) for f in config.faults)
    assert config.faults[0].start == (10, 12.5) and config.faults[1].joint == 3 and config.faults[1].duration is None
    assert [f.to_dict() for f in config.faults] == yaml.safe_load(entries)
    dropout, nan = resolve_faults(config.faults, 0, JOINT_NAMES)
    assert 10 <= dropout.start <= 12.5 and dropout.duration == 0.5 and dropout.channel == -1
    assert nan.channel == 3 and nan.start == 20.0 and nan.duration == float("inf")
