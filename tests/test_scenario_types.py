"""The typed Scenario (heavylift.scenario.schema), its planner registry (heavylift.scenario.planners)
and the robot.spec field: one source of defaults, one registration a planner kind."""

from __future__ import annotations

import dataclasses
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from heavylift.analysis.metrics import plan_duration, task_start_times
from heavylift.core.planning.com_planners import BpbPlanner, BpPlanner, FixedPlanner
from heavylift.core.safety import SafetySettings
from heavylift.exceptions import ConfigError
from heavylift.scenario.load import _defaults, load_scenario, shipped_scenarios
from heavylift.scenario.planners import PLANNER_KINDS, PLANNERS
from heavylift.scenario.schema import SCHEMA, Field, Scenario


def _tree(cls: type) -> dict:
    return {f.name: _tree(f.default_factory) if dataclasses.is_dataclass(f.default_factory) else None  # type: ignore[arg-type]
            for f in dataclasses.fields(cls)}


def test_schema_is_the_tree_of_the_dataclasses_and_their_defaults_are_the_fields():
    def shape(schema: dict) -> dict:
        return {k: shape(v) if isinstance(v, dict) else None for k, v in schema.items()}

    assert shape(SCHEMA) == _tree(Scenario)
    plain = Scenario().to_dict()
    assert plain == _defaults(SCHEMA)  # Scenario() holds exactly the schema's defaults
    assert plain["controller"]["hand_stiffness"] == [3000.0, 1000.0, 3000.0, 150.0, 150.0, 150.0]
    assert isinstance(SCHEMA["planner"]["s_x"], Field)


def test_safety_defaults_have_one_source():
    settings, section = SafetySettings(), Scenario().safety
    assert section.settings == settings
    assert SCHEMA["safety"]["limits"]["joint_velocity"].default == settings.joint_velocity


def test_a_loaded_scenario_round_trips_through_its_plain_form():
    scenario = load_scenario("circle", ["object.mass=12.5"])
    assert scenario.object.mass == 12.5 and isinstance(scenario.object.size, tuple)
    assert Scenario.from_dict(scenario.to_dict()) == scenario
    with pytest.raises(dataclasses.FrozenInstanceError):
        scenario.object.mass = 3.0  # type: ignore[misc]
    heavier = scenario.with_changes(object={"mass": 30.0})
    assert heavier.object.mass == 30.0 and scenario.object.mass == 12.5


@pytest.mark.parametrize("kind", PLANNER_KINDS)
def test_every_planner_kind_builds_from_its_registration(kind):
    planner = load_scenario("pickup", [f"planner.kind={kind}", "planner.s_x=0.5", "planner.p=0.4",
                                       "planner.x_fixed=0.05"]).planner.build()
    expected = {"bpb": BpbPlanner(u_x=0.23, s_x=0.5), "bp": BpPlanner(u_x=0.23, p=0.4),
                "fixed": FixedPlanner(x=0.05), "none": None}[kind]
    assert planner == expected
    assert PLANNERS[kind].compensates_mass == (kind in ("bpb", "bp"))


def test_segment_timing_is_the_sequencers():
    scenario = load_scenario("circle")
    starts = task_start_times(scenario)
    assert starts[0] == 0.0 and all(b > a for a, b in zip(starts, starts[1:]))
    circle = next(t.circle for t in scenario.tasks if t.circle is not None)
    # the circle's turns and its two ramps are part of the plan (a move/hold sum would miss them)
    moves_and_holds = sum(float(t.move) + float(t.hold) for t in scenario.tasks)
    assert plan_duration(scenario) == pytest.approx(moves_and_holds + circle.period * circle.turns + 2 * circle.ramp)


def test_robot_spec_default_and_shipped_profiles():
    assert load_scenario("pickup").robot.spec == "kist19"
    assert load_scenario("pickup", ["robot.spec=g1"]).robot.spec == "g1"


def _pickup_with_spec(path: Path, spec: str) -> None:
    data = yaml.safe_load(shipped_scenarios()["pickup"].read_text())
    data.setdefault("robot", {})["spec"] = spec
    path.write_text(yaml.safe_dump(data))


def test_a_bad_robot_spec_is_one_line_naming_the_file_and_field(tmp_path: Path):
    scenario = tmp_path / "s.yaml"
    _pickup_with_spec(scenario, "nao")
    with pytest.raises(ConfigError, match=r"s\.yaml: robot\.spec \('nao'\): nao: no such robot mapping file"):
        load_scenario(scenario)
    bad = tmp_path / "bad_robot.yaml"
    bad.write_text("name: x\nmodel: nowhere.xml\n")
    _pickup_with_spec(scenario, str(bad))
    # the mapping's own mistake names its own file and key, once (not the scenario's file before it)
    with pytest.raises(ConfigError, match=r"^[^ ]*bad_robot\.yaml: arms: missing$"):
        load_scenario(scenario)
    with pytest.raises(ConfigError, match=r"^--set robot\.spec=talos2: robot\.spec"):
        load_scenario("pickup", ["robot.spec=talos2"])
    out = subprocess.run([sys.executable, "-m", "heavylift.cli.main", "run", str(scenario)],
                         capture_output=True, text=True, cwd=tmp_path)
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "bad_robot.yaml: arms: missing" in lines[0]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad_robot.yaml", "s.yaml"]  # nothing written


def test_unknown_task_and_fault_keys_share_one_message(tmp_path: Path):
    with pytest.raises(ConfigError, match=r"unknown key 'tasks\[0\]\.mvoe' \(known: circle, feedforward"):
        load_scenario("pickup", ["tasks=[{phase: settle, mvoe: 1}]"])
    with pytest.raises(ConfigError, match=r"unknown key 'faults\[0\]\.strat' \(known: channel, duration"):
        load_scenario("pickup", ["faults=[{sensor: ft, kind: dropout, strat: 1}]"])
