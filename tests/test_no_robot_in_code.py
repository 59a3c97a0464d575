"""No robot in code: every joint name comes from the run's robot's mapping, never from the package.

Two checks. The source: no string in ``src/heavylift`` is a mapped joint or sole of a shipped
robot (``robots/*.yaml`` hold them), and ``core.model`` no longer exports kist19's names as the
"default" ones every module used to fall back on. The use: each shipped robot, loaded through its
own pick-up, is driven, logged, fault-injected and plotted by its own joints, and another robot's
joint names are refused where a user may write one (a fault's ``joint``).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import heavylift
import heavylift.core.model as core_model
from heavylift.analysis.friction_metrics import pitch_joints
from heavylift.core.safety.faults import check_faults
from heavylift.exceptions import ConfigError
from heavylift.reports.compare_plots import joint_groups
from heavylift.robots import load_robot_spec, shipped_profiles
from heavylift.scenario.load import load_scenario
from heavylift.sim.factories import robot_of, scene_spec
from heavylift.sim.scene import build_scene

SOURCE = Path(heavylift.__file__).parent
PICKUP = {"kist19": "pickup", "g1": "pickup_g1", "talos": "pickup_talos"}


def _mapped_names(profile: str) -> set[str]:
    """A profile's joint names and sole bodies (names no other mapping file uses as generic words)."""
    spec = load_robot_spec(profile)
    soles = {sole.body for sole in getattr(spec.support, "soles", ())}
    return set(spec.joint_names) | soles


def _string_constants(path: Path) -> list[tuple[int, str]]:
    return [(node.lineno, node.value) for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
            if isinstance(node, ast.Constant) and isinstance(node.value, str)]


def test_every_shipped_robot_has_a_pickup_here() -> None:
    assert set(shipped_profiles()) == set(PICKUP)


def test_no_source_file_names_a_shipped_robots_joint_or_sole() -> None:
    names = {name: profile for profile in shipped_profiles() for name in _mapped_names(profile)}
    assert len(names) > 40  # kist19's 19, G1's 17, TALOS's 16 and its soles
    found = [f"{path.relative_to(SOURCE)}:{line}: '{text}' ({names[text]})"
             for path in sorted(SOURCE.rglob("*.py")) for line, text in _string_constants(path) if text in names]
    assert found == []


def test_the_scan_would_find_a_joint_name_in_code(tmp_path: Path) -> None:
    """Not vacuous: a module with kist19's old friction constant is caught."""
    module = tmp_path / "old.py"
    module.write_text('COM_JOINTS = ("waist_pitch", "chest_pitch")\n', encoding="utf-8")
    names = _mapped_names("kist19")
    assert [text for _, text in _string_constants(module) if text in names] == ["waist_pitch", "chest_pitch"]


def test_core_model_exports_no_default_robots_names() -> None:
    for constant in ("JOINT_NAMES", "TRUNK_JOINTS", "ARM_JOINTS", "PALM_SITES", "BASE_BODY", "FT_SITE"):
        assert not hasattr(core_model, constant), constant


@pytest.mark.parametrize("profile", sorted(PICKUP))
def test_each_robot_runs_on_its_own_names_and_refuses_anothers(profile: str) -> None:
    config = load_scenario(PICKUP[profile])
    robot = robot_of(config)
    own = set(robot.joint_names)
    others = set().union(*(_mapped_names(p) for p in shipped_profiles() if p != profile)) - own
    assert robot.name == profile and own == set(load_robot_spec(profile).joint_names)
    # the plant drives the robot's own joints: the scene's actuated joints are its mapping's
    scene = build_scene(scene_spec(config))
    driven = {scene.model.joint(int(j)).name for j in scene.model.actuator_trnid[scene.actuator_idx, 0]}
    assert driven == own and not driven & others
    # the per-joint plots and the friction analysis follow the robot (its log rows: tests/test_bounds.py)
    covered = sorted(i for _, idx in joint_groups(robot.spec) for i in idx)
    assert covered == list(range(len(robot.joint_names)))
    assert {robot.joint_names[i] for i in pitch_joints(robot)} <= set(robot.spec.trunk)
    assert len(pitch_joints(robot)) >= 1
    # a fault on another robot's joint is refused with one line naming the field
    for name in sorted(others)[:5]:
        entry = [{"sensor": "encoder", "kind": "nan", "start": 1.0, "joint": name}]
        with pytest.raises(ConfigError, match=r"faults\[0\]\.joint must be a joint of the robot") as err:
            check_faults("here", entry, robot.joint_names, robot.name)
        assert "\n" not in str(err.value)
    for name in sorted(own)[:3]:
        check_faults("here", [{"sensor": "encoder", "kind": "nan", "start": 1.0, "joint": name}],
                     robot.joint_names, robot.name)


def test_the_experiment_on_another_robot_is_refused_in_one_line(tmp_path: Path,
                                                                 capsys: pytest.CaptureFixture[str]) -> None:
    """Table 2's grippers are a model variant of kist19: ``--robot g1`` cannot take them."""
    from heavylift.cli.main import main

    assert main(["run", "experiment", "--robot", "g1", "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "robot.model: 'robot_gripper' is a model of the robot 'kist19', not of 'g1'" in err[0]
    assert "tasks[0].grip needs a gripper" in err[0] and not (tmp_path / "run").exists()
