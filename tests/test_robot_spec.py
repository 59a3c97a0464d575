"""Robot mapping files: each mistake is one line naming the YAML file and key; the shipped profiles load."""

from __future__ import annotations

import copy
from pathlib import Path

import pytest
import yaml

from heavylift.cli.main import main
from heavylift.exceptions import HeavyliftError, RobotSpecError
from heavylift.core.model import RobotModel, default_robot_path
from kist19_names import JOINT_NAMES
from heavylift.robots import build_robot, load_robot_spec, shipped_profiles

KIST19 = yaml.safe_load(shipped_profiles()["kist19"].read_text())
GRIPPER = default_robot_path().with_name("robot_gripper.xml")

# A small URDF of our own: base, a 1-joint arm per side, one leg joint to lock, a mesh by package://.
URDF = """<robot name="tiny">
  <link name="base"><inertial><mass value="2"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><mesh filename="package://tiny_description/meshes/tet.stl"/></geometry></collision></link>
  <link name="l_arm"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="r_arm"><inertial><origin xyz="0.1 0 0"/><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="leg"><inertial><origin xyz="0 0 -0.3"/><mass value="3"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="slider"><inertial><mass value="0.1"/><inertia ixx="0.001" iyy="0.001" izz="0.001" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="l_j" type="revolute"><parent link="base"/><child link="l_arm"/><origin xyz="0 0.2 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="40" velocity="1"/></joint>
  <joint name="r_j" type="revolute"><parent link="base"/><child link="r_arm"/><origin xyz="0 -0.2 0.5"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint>
  <joint name="leg_j" type="revolute"><parent link="base"/><child link="leg"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint>
  <joint name="slide_j" type="prismatic"><parent link="base"/><child link="slider"/><axis xyz="1 0 0"/><limit lower="0" upper="0.1" effort="10" velocity="1"/></joint>
</robot>
"""


def _binary_stl() -> bytes:
    """A tetrahedron as binary STL (MuJoCo reads binary STL only)."""
    import struct

    v = [(0, 0, 0), (0.1, 0, 0), (0, 0.1, 0), (0, 0, 0.1)]
    faces = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
    out = b"\0" * 80 + struct.pack("<I", len(faces))
    for f in faces:
        out += struct.pack("<3f", 0, 0, 0) + b"".join(struct.pack("<3f", *v[i]) for i in f) + b"\0\0"
    return out

TINY = {
    "name": "tiny",
    "model": {"file": "tiny/urdf/tiny.urdf", "packages": {"tiny_description": "tiny"}},
    "trunk": [],
    "arms": {"left": ["l_j"], "right": ["r_j"]},
    "palms": {"left": {"body": "l_arm", "pos": [0.2, 0, 0], "normal": [0, -1, 0], "pad": [0.08, 0.06, 0.01]},
              "right": {"body": "r_arm", "pos": [0.2, 0, 0], "normal": [0, 1, 0]}},
    "base": "base",
    "locked": {"leg_j": 0.5},
    "torque_limits": {"r_j": 30},
    "support": {"kind": "plate", "radius": 0.2},
}


def _kist19(tmp_path: Path) -> dict:
    data = copy.deepcopy(KIST19)
    data["model"] = {"file": str(default_robot_path())}
    return data


def _write(tmp_path: Path, data: dict, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.fixture
def tiny(tmp_path: Path) -> Path:
    (tmp_path / "tiny" / "urdf").mkdir(parents=True)
    (tmp_path / "tiny" / "meshes").mkdir()
    (tmp_path / "tiny" / "urdf" / "tiny.urdf").write_text(URDF)
    (tmp_path / "tiny" / "meshes" / "tet.stl").write_bytes(_binary_stl())
    return tmp_path


def _error(path: Path) -> str:
    with pytest.raises(RobotSpecError) as info:
        load_robot_spec(path)
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"{path}: ")
    return message


def test_kist19_is_the_shipped_robot_in_paper_order():
    spec = load_robot_spec("kist19")
    ours = RobotModel()
    assert spec.joint_names == JOINT_NAMES
    assert build_robot(spec).mass == ours.mass  # from the model, not a literal
    assert spec.support.kind == "plate"


@pytest.mark.parametrize("name", ["kist19", "g1", "talos"])
def test_shipped_profiles_load(name):
    spec = load_robot_spec(name)
    assert spec.name == name and spec.dof == len(set(spec.joint_names))
    assert all(v > 0 for v in spec.torque_limits.values()) and set(spec.torque_limits) == set(spec.joint_names + spec.leg_joints)


def test_g1_torque_limits_come_from_the_urdf_effort():
    spec = load_robot_spec("g1")
    assert spec.torque_limits["waist_pitch_joint"] == 35.0
    assert spec.torque_limits["left_wrist_yaw_joint"] == 5.0
    assert spec.torque_limits["left_wrist_roll_joint"] == 25.0


MISTAKES = [
    # (edit of the kist19 mapping, key named in the message, words of the reason)
    (lambda d: d.update(colour="red"), "colour", "unknown key"),
    (lambda d: d["palms"]["left"].update(colour="red"), "palms.left.colour", "unknown key"),
    (lambda d: d["support"].update(height=1), "support.height", "unknown key"),
    (lambda d: d["arms"]["left"].__setitem__(2, "left_knee"), "arms.left[2]", "no joint named 'left_knee'"),
    (lambda d: d["palms"]["right"].update(body="right_hand"), "palms.right.body", "no body named"),
    (lambda d: d.update(base="pelvis"), "base", "no body named"),
    (lambda d: d.update(base="chest"), "base", "not a root body"),
    (lambda d: d["trunk"].append("left_elbow"), "arms.left[4]", "already mapped as trunk[3]"),
    (lambda d: d.update(locked={"waist_yaw": 0.0}), "locked.waist_yaw", "one role"),
    (lambda d: d["palms"]["left"].update(body="right_palm"), "palms.left.body", "not on the left arm's chain"),
    (lambda d: d["arms"]["left"].reverse(), "arms.left[1]", "shoulder to wrist"),
    (lambda d: d.update(name="../evil"), "name", "single path component"),
    (lambda d: d.update(name="a/b"), "name", "single path component"),
    (lambda d: d.update(model={"file": "missing.xml"}), "model.file", "not found"),
    (lambda d: d.update(model={"package": "no-such-dist-heavylift", "path": "x.urdf"}), "model.package", "not an installed"),
    (lambda d: d.update(model={"package": "example-robot-data", "path": "robots/none.urdf"}), "model.path", "not a file"),
    (lambda d: d.update(model={}), "model", "exactly one of"),
    (lambda d: d["home"].update(waist_pitch=3.0), "home.waist_pitch", "outside the joint's range"),
    (lambda d: d["home"].update(base=0.0), "home.base", "not a mapped joint"),
    (lambda d: d.update(torque_limits={"waist_yaw": -5}), "torque_limits.waist_yaw", "must be > 0"),
    (lambda d: d.update(torque_limits={"nope": 5}), "torque_limits.nope", "not a mapped joint"),
    (lambda d: d["support"].update(kind="wheels"), "support.kind", "plate or feet"),
    (lambda d: d["support"].update(radius=-1), "support.radius", "must be > 0"),
    (lambda d: d["palms"]["left"].update(pos=[0, 0]), "palms.left.pos", "list of 3 numbers"),
    (lambda d: d["palms"]["left"].update(normal=[0, 0, 0]), "palms.left.normal", "zero vector"),
    (lambda d: d.pop("base"), "base", "missing"),
    (lambda d: d.update(forearms={"left": {"body": "left_forearm", "pos": [0, -0.035, -0.1], "normal": [0, -1, 0]},
                                  "right": {"body": "right_forearm", "pos": [0, 0.035, -0.1], "normal": [0, 1, 0],
                                            "pad": [0.06, 0.1, 0.01]}}), "forearms.left.pad", "needs its box"),
    (lambda d: d.update(forearms={s: {"body": "chest", "pos": [0, 0, -0.1], "normal": [0, 1, 0],
                                      "pad": [0.06, 0.1, 0.01]} for s in ("left", "right")}),
     "forearms.left.body", "not on the left arm's chain"),
    (lambda d: d.update(forearms={"left": {"body": "left_forearm"}}), "forearms.right", "missing"),
]


@pytest.mark.parametrize("edit,key,why", MISTAKES, ids=[m[1] + ":" + m[2] for m in MISTAKES])
def test_each_mapping_mistake_is_one_line_naming_file_and_key(tmp_path, edit, key, why):
    data = _kist19(tmp_path)
    edit(data)
    message = _error(_write(tmp_path, data))
    assert f": {key}: " in message and why in message, message


def test_non_revolute_mapped_joint(tmp_path):
    data = _kist19(tmp_path)
    data["model"] = {"file": str(GRIPPER)}
    data["arms"]["left"].append("left_finger_upper")
    message = _error(_write(tmp_path, data))
    assert ": arms.left[8]: " in message and "prismatic" in message


def test_no_torque_limit_anywhere(tiny):
    data = copy.deepcopy(TINY)
    data["torque_limits"] = {}
    message = _error(_write(tiny, data))
    assert ": torque_limits.r_j: " in message and "no torque limit" in message  # URDF effort="0"


def test_unresolvable_package_uri(tiny):
    data = copy.deepcopy(TINY)
    del data["model"]["packages"]
    message = _error(_write(tiny, data))
    assert ": model.packages: " in message and "package://tiny_description" in message


def test_not_yaml_and_not_a_mapping(tmp_path):
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    assert "not valid YAML" in _error(bad)
    bad.write_text("- a list\n")
    message = _error(bad)  # the file is what is wrong, not an empty key (issue 25: was "bad.yaml: : must be ...")
    assert f"{bad}: a robot mapping must be a YAML mapping" in message and "got a list" in message
    assert ": :" not in message


def test_unknown_profile_name_lists_the_shipped_ones():
    with pytest.raises(RobotSpecError, match=r"shipped: .*g1.*kist19.*talos"):
        load_robot_spec("nao")


def test_own_urdf_with_package_meshes_locks_and_pads(tiny):
    """A user's URDF: package:// resolved through packages:, the leg locked at 0.5 rad, a pad added."""
    import mujoco
    import numpy as np

    spec = load_robot_spec(_write(tiny, TINY))
    assert spec.torque_limits == {"l_j": 40.0, "r_j": 30.0}  # URDF effort, then the mapping
    built = build_robot(spec)
    m = built.model
    assert m.nq == 2 and built.mass == pytest.approx(7.1)
    leg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "leg")
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    # the leg's CoM (0, 0, -0.3) in its frame, turned 0.5 rad about y: x = -0.3·sin(0.5)
    np.testing.assert_allclose(d.xipos[leg], [-0.3 * np.sin(0.5), 0, -0.3 * np.cos(0.5)], atol=1e-12)
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "hl_palm_pad_left") >= 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "hl_palm_pad_right") < 0
    assert m.nmesh == 1


def test_cli_robot_check_and_list(tmp_path, capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("kist19", "g1", "talos"):
        assert name in out
    assert main(["robot", "check", "g1"]) == 0
    out = capsys.readouterr().out
    assert "waist_pitch_joint" in out and "35.0" in out
    data = _kist19(tmp_path)
    data["arms"]["left"][0] = "nope"
    path = _write(tmp_path, data)
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and str(path) in err and "arms.left[0]" in err
    assert isinstance(RobotSpecError("x"), HeavyliftError)


MJCF = """<mujoco model="tiny_mjcf">
  <compiler angle="degree"/>
  <asset><mesh name="tet" file="package://tiny_description/meshes/tet.stl"/></asset>
  <worldbody>
    <body name="torso" pos="0 0 1.0" euler="0 0 30">
      <freejoint name="float"/>
      <inertial pos="0 0 0.1" mass="5" diaginertia="0.1 0.1 0.1"/>
      <geom type="mesh" mesh="tet"/>
      <body name="l_link" pos="0 0.2 0.3"><joint name="l_j" axis="0 1 0" range="-90 90"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/></body>
      <body name="r_link" pos="0 -0.2 0.3"><joint name="r_j" axis="0 1 0" range="-90 90"/>
        <inertial pos="0.1 0 0" mass="1" diaginertia="0.01 0.01 0.01"/></body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="l_j" gear="2" ctrlrange="-10 10"/>
    <motor joint="r_j" forcerange="-7 7"/>
  </actuator>
</mujoco>
"""


def test_own_mjcf_floating_base_degrees_and_actuator_limits(tiny):
    """An MJCF: the free joint removed (base at the origin), limits from ctrlrange×gear and forcerange,
    ranges read in the file's degrees, a package:// mesh resolved."""
    import numpy as np

    (tiny / "tiny" / "tiny.xml").write_text(MJCF)
    data = copy.deepcopy(TINY)
    data["model"] = {"file": "tiny/tiny.xml", "packages": {"tiny_description": "tiny"}}
    data["base"] = "torso"
    data["palms"] = {s: {"body": f"{s[0]}_link", "pos": [0.2, 0, 0], "normal": [0, 1 if s == "right" else -1, 0]}
                     for s in ("left", "right")}
    data["locked"] = {}
    data["torque_limits"] = {}
    data["home"] = {"l_j": 1.5}  # [rad]: inside ±90°
    spec = load_robot_spec(_write(tiny, data))
    assert spec.torque_limits == {"l_j": 20.0, "r_j": 7.0}
    built = build_robot(spec)
    assert built.model.nq == 2 and built.model.nmesh == 1
    np.testing.assert_allclose(built.joint_range, np.radians([[-90, 90], [-90, 90]]), atol=1e-12)
    np.testing.assert_array_equal(built.model.body_pos[built.base_body], 0.0)
    data["home"] = {"l_j": 2.0}  # 115°: outside
    assert ": home.l_j: " in _error(_write(tiny, data))


# ----------------------------------------------------------------------- issue 25 class 3: bad numbers in a model


@pytest.mark.parametrize("old, new, names", [
    ('<limit lower="-1" upper="1" effort="40"', '<limit lower="nan" upper="1" effort="40"',
     "joint 'l_j' <limit> lower='nan': not a finite number"),
    ('<limit lower="-1" upper="1" effort="40"', '<limit lower="1" upper="-1" effort="40"',
     "joint 'l_j' <limit> lower='1' is above upper='-1': the limits are inverted"),
    ('<limit lower="-1" upper="1" effort="40"', '<limit lower="-1" upper="inf" effort="40"',
     "joint 'l_j' <limit> upper='inf': not a finite number"),
    ('upper="1" effort="40"', 'upper="1" effort="-inf"', "joint 'l_j' <limit> effort='-inf': not a finite number"),
    ('upper="1" effort="40"', 'upper="1" effort="-40"', "joint 'l_j' <limit> effort='-40': must not be negative"),
    ('<mass value="3"/>', '<mass value="NaN"/>', "link 'leg' <mass> value='NaN': not a finite number"),
    ('<mass value="3"/>', '<mass value="-3"/>', "link 'leg' <mass> value='-3': must not be negative"),
    ('<link name="leg"><inertial><origin xyz="0 0 -0.3"/><mass value="3"/><inertia ixx="0.01"',
     '<link name="leg"><inertial><origin xyz="0 0 -0.3"/><mass value="3"/><inertia ixx="inf"',
     "link 'leg' <inertia> ixx='inf': not a finite number"),
    ('<origin xyz="0.1 0 0"/><mass value="1"/>', '<origin xyz="0.1 nan 0"/><mass value="1"/>',
     "link 'l_arm' <origin> xyz='0.1 nan 0': not a finite number"),
])
def test_a_non_finite_or_inverted_number_in_a_urdf_is_one_line_naming_file_part_and_attribute(
        old, new, names, tiny, monkeypatch, capsys):
    urdf = tiny / "tiny" / "urdf" / "tiny.urdf"
    assert old in URDF
    urdf.write_text(URDF.replace(old, new, 1))
    path = _write(tiny, {**TINY, "model": {"file": str(urdf), "packages": {"tiny_description": str(tiny / "tiny")}}})
    work = tiny / "work"
    work.mkdir()
    monkeypatch.chdir(work)  # MuJoCo writes its warnings to MUJOCO_LOG.TXT in the working folder
    assert main(["robot", "check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{urdf}: {names}" in err[0] and str(path) in err[0], err
    assert list(work.iterdir()) == []


def test_a_non_finite_number_in_an_mjcf_is_one_line_and_writes_nothing(tmp_path, monkeypatch, capsys):
    text = default_robot_path().read_text()
    assert 'range="' in text
    start = text.index('range="') + len('range="')
    bad = tmp_path / "robot_nan.xml"
    first = text.index(" ", start)  # the lower end of the first joint's range
    bad.write_text(text[:start] + "nan" + text[first:])
    monkeypatch.chdir(tmp_path)
    assert main(["model", "--model", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and f"{bad}: joint '" in err[0] and "range='nan " in err[0] and "not a finite number" in err[0], err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["robot_nan.xml"]
