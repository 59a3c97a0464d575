"""Reach envelope, trunk CoM range and planner bounds (``heavylift.robots.envelope``) against the model.

Each number ``heavylift robot check`` prints is checked against a physical fact computed here
independently from MuJoCo: a palm cannot get farther from its shoulder than the sum of the arm's
link lengths; the extremes are attained at reachable poses inside the joint ranges and no other
pose beats them; the CoM range's ends are the CoM MuJoCo computes at those trunk poses, with each
trunk joint at a limit or at a stationary point; the planner bounds keep the CoM inside the
support region.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from heavylift.cli.main import main
from heavylift.robots import build_robot, load_robot_spec
from heavylift.robots.envelope import (
    base_height,
    finite_range,
    lowest_point,
    reach_envelope,
    suggest_planner_bounds,
    trunk_com_range,
)

ALEX = Path(__file__).resolve().parents[1] / "examples" / "robots" / "alex.yaml"
ROBOTS = ["kist19", "g1", "talos", str(ALEX)]


@pytest.fixture(scope="module", params=ROBOTS, ids=lambda r: Path(r).stem)
def built(request):
    return build_robot(load_robot_spec(request.param))


def _fk(built, q):
    m = built.model
    d = mujoco.MjData(m)
    d.qpos[built.qpos_adr] = q
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    return d


def _chain(built, side):
    """Shoulder anchor and the sum of the arm's link lengths: joint anchor to anchor, then to the palm."""
    d = _fk(built, built.home)
    ids = built.joint_ids[built.arm_slices[side]]
    pts = np.array([d.xanchor[j] for j in ids] + [d.site_xpos[built.palm_site[side]]])
    return pts[0], float(np.linalg.norm(np.diff(pts, axis=0), axis=1).sum())


@pytest.mark.parametrize("side", ["left", "right"])
def test_reach_is_bounded_by_the_arm_links(built, side):
    env = reach_envelope(built, side)
    shoulder, length = _chain(built, side)
    np.testing.assert_allclose(env.shoulder, shoulder, atol=1e-12)
    assert env.max_radius <= length + 1e-9
    # the arm stretched straight (every arm joint at 0, inside each range here) is a pose it reaches
    q = built.home.copy()
    q[built.arm_slices[side]] = 0.0
    straight = np.linalg.norm(_fk(built, q).site_xpos[built.palm_site[side]] - shoulder)
    assert env.max_radius >= straight - 1e-9
    lo, hi = env.x_range
    assert shoulder[0] - length - 1e-9 <= lo < hi <= shoulder[0] + length + 1e-9
    lo, hi = env.z_range
    assert shoulder[2] - length - 1e-9 <= lo < hi <= shoulder[2] + length + 1e-9


@pytest.mark.parametrize("with_trunk", [False, True])
def test_envelope_points_are_reached_and_no_pose_goes_beyond(built, with_trunk):
    side = "left"
    env = reach_envelope(built, side, with_trunk=with_trunk)
    lo, hi = finite_range(built)
    moving = np.zeros(built.dof, dtype=bool)
    moving[built.arm_slices[side]] = True
    if with_trunk:
        moving[built.trunk_slice] = True
    for q, p, h, d in zip(env.poses, env.points, env.support, env.directions, strict=True):
        assert np.all(q >= lo - 1e-12) and np.all(q <= hi + 1e-12)
        np.testing.assert_array_equal(q[~moving], built.home[~moving])
        np.testing.assert_allclose(_fk(built, q).site_xpos[built.palm_site[side]], p, atol=1e-12)
        assert h == pytest.approx(d @ p[[0, 2]], abs=1e-12)
    rng = np.random.default_rng(12345)  # not the envelope's own samples
    worst = -np.inf
    for _ in range(400):
        q = built.home.copy()
        q[moving] = rng.uniform(lo[moving], hi[moving])
        p = _fk(built, q).site_xpos[built.palm_site[side]][[0, 2]]
        worst = max(worst, float(np.max(env.directions @ p - env.support)))
    assert worst <= 1e-9, worst


def _trunk_pose(built, q_trunk):
    q = built.home.copy()
    q[built.trunk_slice] = q_trunk
    return q


def test_com_range_ends_are_mujoco_com_at_the_trunk_limits(built):
    com = trunk_com_range(built)
    np.testing.assert_allclose(com.home, _fk(built, built.home).subtree_com[built.base_body], atol=1e-12)
    lo, hi = (r[built.trunk_slice] for r in finite_range(built))
    ends = {"x_min": (0, com.x[0], -1), "x_max": (0, com.x[1], 1),
            "z_min": (2, com.z[0], -1), "z_max": (2, com.z[1], 1)}
    jac = np.zeros((3, built.model.nv))
    for name, (axis, value, sign) in ends.items():
        q_trunk = com.poses[name]
        d = _fk(built, _trunk_pose(built, q_trunk))
        assert d.subtree_com[built.base_body][axis] == pytest.approx(value, abs=1e-12), name
        # optimality: each trunk joint sits at a limit it pushes against, or the CoM is stationary in it
        mujoco.mj_jacSubtreeCom(built.model, d, jac, built.base_body)
        grad = sign * jac[axis, built.dof_adr[built.trunk_slice]]
        at_lo, at_hi = np.isclose(q_trunk, lo, atol=1e-9), np.isclose(q_trunk, hi, atol=1e-9)
        stuck = (at_lo & (grad <= 1e-9)) | (at_hi & (grad >= -1e-9))
        assert np.all(stuck | (np.abs(grad) < 2e-4)), (name, q_trunk, grad)
        if axis == 0:  # leaning is bounded by the joint limits; the highest CoM may be upright inside them
            assert stuck.any(), (name, q_trunk)
    rng = np.random.default_rng(7)
    for q_trunk in rng.uniform(lo, hi, size=(300, len(lo))):
        c = _fk(built, _trunk_pose(built, q_trunk)).subtree_com[built.base_body]
        assert com.x[0] - 1e-9 <= c[0] <= com.x[1] + 1e-9
        assert com.z[0] - 1e-9 <= c[2] <= com.z[1] + 1e-9


def test_planner_bounds_keep_the_com_inside_the_support(built):
    margin, plate = 0.02, 0.02
    pb = suggest_planner_bounds(built, margin, plate)
    region = built.support
    assert pb.u_x == pytest.approx(region.front_edge_x - margin, abs=1e-15)
    h = base_height(built, plate)
    assert pb.base_height == h
    for z, q_trunk in ((pb.l_z, pb.l_z_pose), (pb.u_z, pb.u_z_pose)):
        c = _fk(built, _trunk_pose(built, q_trunk)).subtree_com[built.base_body]
        assert c[2] + h == pytest.approx(z, abs=1e-12)
        assert region.margin(c[:2]) >= margin
    com = trunk_com_range(built)
    assert com.z[0] + h - 1e-9 <= pb.l_z <= pb.u_z <= com.z[1] + h + 1e-9
    if region.margin(com.home[:2]) >= margin:  # the home pose is one of the admissible poses
        assert pb.l_z - 1e-9 <= com.home[2] + h <= pb.u_z + 1e-9


def test_base_height_above_the_floor():
    kist = build_robot(load_robot_spec("kist19"))
    assert lowest_point(kist) >= 0 and base_height(kist, 0.03) == 0.03  # the base sits on the plate
    talos = build_robot(load_robot_spec("talos"))
    assert base_height(talos, 0.03) == -talos.support.floor_z  # on its own soles
    g1 = build_robot(load_robot_spec("g1"))  # on a plate under its soles: its locked legs hang below
    m, d = g1.model, _fk(g1, g1.home)
    feet = [g for g in range(m.ngeom) if "ankle" in mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, m.geom_bodyid[g])
            and (m.geom_contype[g] or m.geom_conaffinity[g])]
    assert feet and min(d.geom_xpos[g][2] for g in feet) < -0.7
    assert base_height(g1, 0.03) == pytest.approx(0.03 - lowest_point(g1), abs=1e-15)
    assert lowest_point(g1) < min(d.geom_xpos[g][2] for g in feet)


def test_cli_check_prints_reach_com_and_bounds(capsys):
    assert main(["robot", "check", str(ALEX)]) == 0
    out = capsys.readouterr().out
    for text in ("LeftElbowPitch", "palms' reach in the sagittal plane", "over the trunk's ranges",
                 "u_x = front edge − margin = 0.230 m", f"heavylift run pickup --robot {ALEX}"):
        assert text in out, text
    assert "| 7 | right arm 0 | RightShoulderPitch | -180.0 … 70.0 | 150.0 |" in out  # mapping's limit


def test_cli_check_margin_too_large_is_one_line(capsys):
    assert main(["robot", "check", "kist19", "--margin", "0.3"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "kist19.yaml: support:" in err and "0.3 m inside" in err
    with pytest.raises(SystemExit) as exc:
        main(["robot", "check", "kist19", "--margin", "-1"])
    assert exc.value.code == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--margin" in err


def test_no_trunk_leaves_the_home_com_and_the_arms_reach(tmp_path):
    """A mapping with an empty trunk: the CoM range is the home CoM; reach with or without trunk agree."""
    import yaml

    from heavylift.core.model import default_robot_path
    from heavylift.robots import shipped_profiles

    data = yaml.safe_load(shipped_profiles()["kist19"].read_text())
    data["model"] = {"file": str(default_robot_path())}
    for joint in data["trunk"]:
        data["home"].pop(joint, None)
    data["trunk"] = []
    path = tmp_path / "armsonly.yaml"
    path.write_text(yaml.safe_dump(data))
    armsonly = build_robot(load_robot_spec(path))
    com = trunk_com_range(armsonly)
    assert com.x == (com.home[0], com.home[0]) and com.z == (com.home[2], com.home[2])
    pb = suggest_planner_bounds(armsonly, 0.02, 0.02)
    assert pb.l_z == pb.u_z == pytest.approx(com.home[2] + 0.02, abs=1e-15)
    a, b = reach_envelope(armsonly, "right"), reach_envelope(armsonly, "right", with_trunk=True)
    np.testing.assert_array_equal(a.support, b.support)
