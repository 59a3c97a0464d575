"""Scenario files and --set overrides: validated at load, one clear line per mistake."""

import re
import subprocess
import sys

import pytest

from heavylift.cli.main import main
from heavylift.scenario.load import load_scenario, shipped_scenarios
from heavylift.exceptions import ConfigError


def test_shipped_scenarios_load():
    assert {"pickup", "pickup_quick"} <= set(shipped_scenarios())
    for name in shipped_scenarios():
        config = load_scenario(name)
        assert config.tasks


@pytest.mark.parametrize("key, value, field, expected", [
    ("object.mass", "25", ("object", "mass"), 25.0),
    ("object.x", "0.55", ("object", "x"), 0.55),
    ("object.z", "0.3", ("object", "z"), 0.3),
    ("plate.radius", "0.3", ("plate", "radius"), 0.3),
    ("planner.tau", "0", ("planner", "tau"), 0.0),
    ("sensor.ft_noise_std", "2", ("sensor", "ft_noise_std"), 2.0),
])
def test_required_dotted_keys_work_with_set(key, value, field, expected):
    config = load_scenario("pickup", [f"{key}={value}"])
    assert getattr(getattr(config, field[0]), field[1]) == expected


def test_planner_and_seed_arguments_override():
    config = load_scenario("pickup", planner="bp", seed=7)
    assert config.planner.kind == "bp" and config.seed == 7


@pytest.mark.parametrize("override, message", [
    ("object.mas=25", "unknown key 'object.mas'"),
    ("object.mass=heavy", "object.mass: must be a number"),
    ("object.mass=-5", "object.mass: must be in [0.01, 1000] kg"),
    ("plate.radius=0", "plate.radius: must be in [0.05, 2] m"),
    ("planner.kind=magic", "planner.kind: must be one of"),
    ("planner.tau=-1", "planner.tau: must be in [0, 60] s"),
    ("object.size=[1,2]", "object.size: must be a list of 3 numbers"),
    ("seed=1.5", "seed: must be a whole number"),
    ("object.mass", "expected KEY=VALUE"),
    ("object.z=0.05", "object.z must leave the box above the floor"),
])
def test_bad_overrides_name_the_key(override, message):
    with pytest.raises(ConfigError, match=re.escape(message)):
        load_scenario("pickup", [override])


def test_bad_files_name_the_file(tmp_path):
    broken = tmp_path / "broken.yaml"
    broken.write_text("name: x\nplate: {radius: [\n")
    with pytest.raises(ConfigError, match=f"{broken}: not valid YAML at line"):
        load_scenario(broken)
    unknown = tmp_path / "unknown.yaml"
    unknown.write_text("name: x\nplanet: {radius: 1}\ntasks: [{phase: hold, hold: 1}]\n")
    with pytest.raises(ConfigError, match=f"{unknown}: unknown key 'planet'"):
        load_scenario(unknown)
    with pytest.raises(ConfigError, match="no such scenario file"):
        load_scenario(tmp_path / "missing.yaml")
    bad_task = tmp_path / "bad_task.yaml"
    bad_task.write_text("tasks: [{phase: approach, left: [0.6, 0.2], move: 1}]\n")
    with pytest.raises(ConfigError, match=r"tasks\[0\].left: must be a list of 3 numbers"):
        load_scenario(bad_task)


def test_yaml_cannot_run_code(tmp_path):
    evil = tmp_path / "evil.yaml"
    evil.write_text("name: !!python/object/apply:os.system ['echo pwned']\ntasks: [{phase: hold, hold: 1}]\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_scenario(evil)


def test_cli_bad_input_is_one_line_and_exit_2(capsys):
    assert main(["run", "pickup", "--set", "object.mass=-1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "object.mass" in err[0] and "Traceback" not in err[0]


def test_cli_unknown_planner_exits_2():
    proc = subprocess.run([sys.executable, "-m", "heavylift.cli.main", "run", "pickup", "--planner", "magic"],
                          capture_output=True, text=True)
    assert proc.returncode == 2 and "invalid choice" in proc.stderr and "Traceback" not in proc.stderr


def test_cli_missing_model_file_exits_2(tmp_path, capsys):
    assert main(["model", "--model", str(tmp_path / "nope.xml")]) == 2
    assert "nope.xml: model file not found" in capsys.readouterr().err


def test_run_help_lists_every_shipped_scenario(capsys):
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    text = " ".join(capsys.readouterr().out.split())  # argparse wraps the help
    names = sorted(shipped_scenarios())
    assert len(names) >= 2 and all(name in text for name in names)
    assert "pickup, ..." not in text


def test_a_qp_comparison_gets_its_own_default_folder():
    from heavylift.cli.commands.compare import default_compare_dir

    jt, qp = load_scenario("pickup", []), load_scenario("pickup", ["controller.kind=qp"])
    assert default_compare_dir(jt, [None]).name == "compare-pickup"  # the name the docs use
    assert default_compare_dir(qp, [None]).name == "compare-pickup-qp"
    assert default_compare_dir(jt, ["jt", "qp"]).name == "compare-pickup"  # both inside, one folder per run
