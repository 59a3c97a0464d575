"""``heavylift robot init``: a mapping drafted from the kinematic tree alone reproduces the roles of
the hand-written mappings (kist19 from its MJCF, G1, TALOS, the Alex example) and passes
``robot check`` unchanged."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml

from heavylift.cli.main import main
from heavylift.robots import build_robot, load_robot_spec, shipped_profiles
from heavylift.robots.spec import FeetSupport

pytest.importorskip("cmeel")
EXAMPLE = Path(__file__).parent.parent / "examples" / "robots" / "alex.yaml"
MAPPINGS = {**{n: shipped_profiles()[n] for n in ("kist19", "g1", "talos")}, "alex": EXAMPLE}


@pytest.mark.parametrize("name", sorted(MAPPINGS))
def test_the_draft_has_the_hand_written_roles_and_passes_robot_check(name, tmp_path, capsys) -> None:
    written = load_robot_spec(MAPPINGS[name])
    out = tmp_path / f"{name}.yaml"
    assert main(["robot", "init", str(written.model.file), "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert "mapped DOF: " in printed and "suggested planner bounds" in printed  # robot check ran on it
    drafted = load_robot_spec(out)  # unchanged: the file as drafted validates against its model
    built = build_robot(drafted)
    assert drafted.base == written.base
    assert drafted.trunk == written.trunk
    assert dict(drafted.arms) == dict(written.arms)
    if isinstance(written.support, FeetSupport):
        assert isinstance(drafted.support, FeetSupport)
        assert [s.body for s in drafted.support.soles] == [s.body for s in written.support.soles]
    # the legs (every joint not in the arms and trunk) are locked, listed with a comment
    text = out.read_text()
    assert "locked (active legs are not supported yet)" in text or not isinstance(drafted.support, FeetSupport)
    assert set(drafted.locked) >= set(written.locked) | set(written.leg_joints)
    # the palms face each other at the zero pose: the pad normals, in the world, point at the other hand
    import mujoco

    data = mujoco.MjData(built.model)
    mujoco.mj_kinematics(built.model, data)
    left, right = (data.site_xpos[built.palm_site[s]] for s in ("left", "right"))
    for side, here, there in (("left", left, right), ("right", right, left)):
        rot = data.site_xmat[built.palm_site[side]].reshape(3, 3)
        assert (rot @ built.palm_normal[side]) @ (there - here) > 0


def test_init_never_replaces_a_file_without_force(tmp_path, capsys) -> None:
    model = load_robot_spec("g1").model.file
    out = tmp_path / "mine.yaml"
    out.write_text("my own notes\n")
    assert main(["robot", "init", str(model), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(out) in err and "--force" in err
    assert out.read_text() == "my own notes\n"
    assert main(["robot", "init", str(model), "--out", str(out), "--force"]) == 0
    assert yaml.safe_load(out.read_text())["base"] == "pelvis"
    assert [p.name for p in tmp_path.iterdir()] == ["mine.yaml"]  # no temporary left beside it


def test_init_of_a_missing_model_is_one_line(tmp_path, capsys) -> None:
    assert main(["robot", "init", str(tmp_path / "nope.urdf"), "--out", str(tmp_path / "x.yaml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "nope.urdf" in err
    assert not (tmp_path / "x.yaml").exists()
