"""Each controller's own settings section (heavylift.scenario.controller_sections): ``controller.qp.*``,
and the old flat ``controller.qp_*`` keys, which load with one deprecation line."""

from __future__ import annotations

from pathlib import Path

import pytest

from heavylift.exceptions import ConfigError
from heavylift.scenario.load import load_scenario, shipped_scenarios
from heavylift.scenario.schema import SCHEMA


def test_the_nested_key_sets_the_qp_s_setting() -> None:
    config = load_scenario("pickup_quick", ["controller.qp.effort_weight=12"])
    assert config.controller.qp.effort_weight == 12.0
    assert config.controller.settings_of("qp").effort_weight == 12.0
    assert config.to_dict()["controller"]["qp"]["effort_weight"] == 12.0
    assert config.controller.settings_of("jt") is None


def test_a_flat_key_in_a_file_loads_with_one_line_naming_the_file_and_the_new_keys(
        tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "old.yaml"
    path.write_text("name: old\ncontroller:\n  qp_effort_weight: 3\n  qp_palm_kp: 450\n")
    config = load_scenario(path)
    assert (config.controller.qp.effort_weight, config.controller.qp.palm_kp) == (3.0, 450.0)
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 1
    assert str(path) in lines[0] and "controller.qp.effort_weight" in lines[0] and "controller.qp.palm_kp" in lines[0]
    load_scenario(path)  # said once per file and process
    assert capsys.readouterr().err == ""


def test_a_flat_set_works_and_says_so(capsys: pytest.CaptureFixture[str]) -> None:
    config = load_scenario("pickup_quick", ["controller.qp_torque_weight=0.002"])
    assert config.controller.qp.torque_weight == 0.002
    err = capsys.readouterr().err
    assert "--set controller.qp_torque_weight" in err and "controller.qp.torque_weight" in err


def test_a_flat_and_a_nested_key_together_are_one_line(tmp_path: Path) -> None:
    path = tmp_path / "both.yaml"
    path.write_text("controller:\n  qp_effort_weight: 3\n  qp:\n    effort_weight: 4\n")
    with pytest.raises(ConfigError, match="both given"):
        load_scenario(path)


def test_a_nested_value_out_of_range_names_its_dotted_key() -> None:
    with pytest.raises(ConfigError, match=r"controller\.qp\.polygon_sides"):
        load_scenario("pickup_quick", ["controller.qp.polygon_sides=2"])


def test_no_shipped_file_uses_a_flat_key() -> None:
    """Every shipped scenario and robot profile is in the nested form (no deprecation line)."""
    flat = [f"qp_{name}" for name in SCHEMA["controller"]["qp"]]
    folder = next(iter(shipped_scenarios().values())).parent
    files = [*folder.glob("*.yaml"), *(folder.parent.parent / "robots").glob("*.yaml")]
    assert len(files) > 10
    offenders = [(f.name, key) for f in files for key in flat if f"{key}:" in f.read_text()]
    assert not offenders


def test_a_scenario_with_its_controller_sections_survives_a_trip_to_a_worker_process() -> None:
    """Sweeps and compare send scenarios to worker processes: the sections built from the registry
    are found by name when unpickled."""
    import pickle

    config = load_scenario("pickup_quick", {"controller.kind": "qp", "controller.qp.effort_weight": 7.0})
    back = pickle.loads(pickle.dumps(config))
    assert back == config and back.controller.qp.effort_weight == 7.0
