"""Issue 16 item 4: a robot profile's pick-up defaults (the mapping's ``pickup:`` section).

``heavylift run pickup --robot g1`` resolves to the same scenario as the shipped ``pickup_g1``
(object, plate, tasks, gains), the user's ``--set`` wins over the profile, the profile's targets
are in the box's frame so the whole task moves with the box, and a mistake in the section is one
line naming the mapping file and the key. No simulation: these are facts of the resolved scenario.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from heavylift.cli.main import main
from heavylift.exceptions import ConfigError, HeavyliftError, RobotSpecError
from heavylift.robots import load_robot_spec, shipped_profiles
from heavylift.scenario.load import load_scenario
from heavylift.sim.factories import build_segments

ZERO = {"left": np.zeros(3), "right": np.zeros(3)}


def _resolved(config) -> dict:
    """The scenario as data, without what names it (name, description, source)."""
    data = config.to_dict()
    for key in ("name", "description", "source"):
        data.pop(key)
    return data


def _targets(config) -> np.ndarray:
    """Every segment's world-frame palm targets [m] (build_segments: object frame, raise resolved)."""
    return np.array([[s.left, s.right] for s in build_segments(config, ZERO) if s.left is not None])


@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_pickup_with_robot_is_the_shipped_robot_pickup(robot):
    swapped = load_scenario("pickup", [f"robot.spec={robot}"])
    shipped = load_scenario(f"pickup_{robot}")
    assert _resolved(swapped) == _resolved(shipped)
    assert swapped.robot.spec == robot and swapped.object.mass == shipped.object.mass
    # and not kist19's Table 1 box: the 20 kg box at x 0.60 m is gone
    assert swapped.object.mass < 20.0 and swapped.object.x < 0.60
    np.testing.assert_array_equal(_targets(swapped), _targets(shipped))


def test_cli_robot_flag_is_the_same_as_set_robot_spec():
    from heavylift.cli.commands.run import scenario_changes

    class Args:
        robot, overrides = "g1", ["object.mass=1.5"]

    config = load_scenario("pickup", scenario_changes(Args()))
    assert config.robot.spec == "g1"
    assert config.object.mass == 1.5  # the user's --set wins over the profile's 2 kg
    assert config.object.size == load_scenario("pickup_g1").object.size  # the rest is G1's
    assert config.plate.radius == 0.20


def test_user_set_wins_over_the_profile_whatever_the_order():
    for order in (["object.mass=1.5", "robot.spec=g1"], ["robot.spec=g1", "object.mass=1.5"]):
        assert load_scenario("pickup", order).object.mass == 1.5
    tasks = "tasks=[{phase: settle, hold: 1.0}, {phase: hold, hold: 1.0}]"
    assert len(load_scenario("pickup", ["robot.spec=g1", tasks]).tasks) == 2


def test_the_whole_task_moves_with_the_box():
    """The profile's targets are in the box's frame: +4 cm in object.x moves every target 4 cm."""
    base = load_scenario("pickup_g1")
    moved = load_scenario("pickup_g1", ["object.x=0.36", "object.z=0.80"])
    shift = _targets(moved) - _targets(base)
    np.testing.assert_allclose(shift[..., 0], 0.04, atol=1e-12)
    np.testing.assert_allclose(shift[..., 1], 0.0, atol=1e-12)
    np.testing.assert_allclose(shift[..., 2], -0.05, atol=1e-12)


def test_kist19_profile_reproduces_table_1_bit_for_bit():
    """A pick-up written for G1 run on kist19 takes kist19's profile: Table 1's box and targets."""
    table1 = load_scenario("pickup")
    back = load_scenario("pickup_g1", ["robot.spec=kist19"])
    for section in ("object", "plate", "planner", "controller"):
        assert getattr(back, section) == getattr(table1, section), section
    np.testing.assert_array_equal(_targets(back), _targets(table1))
    assert _targets(table1)[-1].tolist() == [[0.20, -0.20, 0.60], [0.20, 0.20, 0.60]]


def test_a_file_naming_its_robot_keeps_its_own_values(tmp_path):
    """Same robot in the file and the run: the profile fills only what the file leaves out."""
    path = tmp_path / "mine.yaml"
    path.write_text("name: mine\nrobot: {spec: g1}\nobject: {mass: 3.0}\n")
    config = load_scenario(path)
    assert config.object.mass == 3.0
    assert config.object.size == load_scenario("pickup_g1").object.size
    assert config.tasks == load_scenario("pickup_g1").tasks


def test_kist19_pickup_is_unchanged_by_its_own_profile():
    """pickup.yaml names no robot (kist19) and gives every key kist19's profile does."""
    assert load_scenario("pickup").to_dict() == load_scenario("pickup", ["robot.spec=kist19"]).to_dict()
    assert load_scenario("pickup").tasks[-2].frame == "world"  # Table 1's literal row 3


@pytest.mark.parametrize("name", ["circle", "experiment"])
def test_scenarios_outside_the_pickup_family_keep_their_tasks(name):
    own = load_scenario(name)
    try:
        swapped = load_scenario(name, ["robot.spec=g1"])
    except HeavyliftError:  # experiment's robot.model (kist19's gripper MJCF) does not fit G1: refused,
        return  # one line, exit 2 in the CLI; at least it did not quietly become a pick-up
    assert swapped.tasks == own.tasks and swapped.object == own.object


def test_every_shipped_profile_carries_pickup_defaults():
    for name in shipped_profiles():
        spec = load_robot_spec(name)
        assert spec.pickup["tasks"] and spec.pickup["object"]["mass"] > 0, name


def _g1_with(tmp_path: Path, edit) -> Path:
    data = yaml.safe_load((shipped_profiles()["g1"]).read_text())
    edit(data["pickup"])
    path = tmp_path / "my_g1.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


BAD = [
    (lambda p: p["object"].update(colour="red"), "pickup.object.colour", "unknown key"),
    (lambda p: p["object"].update(mass=-1.0), "pickup.object.mass", "must be"),
    (lambda p: p["tasks"][1].update(frame="box"), "tasks[1].frame", "'world' or 'object'"),
]


@pytest.mark.parametrize("edit,key,why", BAD, ids=[b[0].__name__ + b[1] for b in BAD])
def test_a_bad_pickup_value_is_one_line_naming_file_and_key(tmp_path, edit, key, why, capsys):
    path = _g1_with(tmp_path, edit)
    with pytest.raises(ConfigError) as info:
        load_scenario("pickup", [f"robot.spec={path}"])
    message = str(info.value)
    assert "\n" not in message and str(path) in message and key in message and why in message, message
    assert main(["run", "pickup", "--robot", str(path), "--no-plots", "--quiet",
                 "--out", str(tmp_path / "run")]) == 2
    assert not (tmp_path / "run").exists()
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and str(path) in err[0], err


@pytest.mark.parametrize("section,value,why", [("wings", {}, "unknown key"), ("object", 3, "must be a mapping"),
                                               ("tasks", [], "non-empty list")])
def test_a_bad_pickup_section_fails_the_mapping_load(tmp_path, section, value, why):
    path = _g1_with(tmp_path, lambda p: p.__setitem__(section, value))
    with pytest.raises(RobotSpecError) as info:
        load_robot_spec(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: pickup.{section}: ") and why in message, message


@pytest.mark.parametrize("robot,final", [("g1", (0.26, 0.0, 1.00)), ("talos", (0.29, 0.0, 1.12))])
def test_object_frame_lift_targets_are_where_the_box_goes_not_the_grip(robot, final):
    """The success check's lift target: the final lift's palm midpoint less the grip offset (the
    squeeze's midpoint, zero for a box gripped at its centre), not less the final lift's own
    object-frame offset. The default boxes give the former world-frame finals exactly [m]."""
    from heavylift.analysis.metrics import grip_offset, lift_target

    config = load_scenario(f"pickup_{robot}")
    assert np.array_equal(grip_offset(config), np.zeros(3))
    assert np.array_equal(lift_target(config, ZERO), np.array(final))
