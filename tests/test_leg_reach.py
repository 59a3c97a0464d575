"""Active legs in the mapping (``legs:``) and the legs' reach (:mod:`heavylift.robots.leg_reach`),
checked against Pinocchio's forward kinematics of the same URDF, never against numbers of a run."""

from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import yaml

from heavylift.cli.main import main
from heavylift.exceptions import RobotSpecError
from heavylift.robots import build_robot, load_robot_spec, shipped_profiles
from heavylift.robots.leg_reach import leg_reach

TALOS = yaml.safe_load(shipped_profiles()["talos"].read_text())


@pytest.fixture(scope="module")
def talos():
    spec = load_robot_spec("talos")
    return spec, build_robot(spec), build_robot(spec, active_legs=True)


@pytest.fixture(scope="module")
def reach(talos):
    return leg_reach(talos[2])


class _Pinocchio:
    """TALOS's full URDF in Pinocchio (base fixed at the origin): frames at a pose of the build."""

    def __init__(self, spec, built) -> None:
        self.spec, self.built = spec, built
        self.model = pin.buildModelFromUrdf(str(spec.model.file))
        self.data = self.model.createData()

    def place(self, q_build):
        q = pin.neutral(self.model)
        for jid in range(1, self.model.njoints):
            name = self.model.names[jid]
            idx = self.model.joints[jid].idx_q
            q[idx] = q_build[self.built.joint_names.index(name)] if name in self.built.joint_names \
                else self.spec.locked_value(name)
        pin.forwardKinematics(self.model, self.data, q)
        pin.updateFramePlacements(self.model, self.data)
        return q

    def frame(self, body):
        return self.data.oMf[self.model.getFrameId(body)]

    def measures(self, q_build):
        """(pelvis height, lower palm height, sole rotations, CoM margin in the soles' box) [m]."""
        q = self.place(q_build)
        soles = self.spec.support.soles
        corners, rotations = [], []
        for sole in soles:
            f = self.frame(sole.body)
            rotations.append(f.rotation.copy())
            hx, hy = sole.size[0] / 2, sole.size[1] / 2
            for sx in (-1, 1):
                for sy in (-1, 1):
                    corners.append(f.act(np.asarray(sole.pos) + [sx * hx, sy * hy, 0.0]))
        corners = np.array(corners)
        floor = corners[:, 2].mean()
        palms = [self.frame(self.spec.palms[s].body).act(np.asarray(self.spec.palms[s].pos))[2]
                 for s in ("left", "right")]
        com = pin.centerOfMass(self.model, self.data, q)
        lo, hi = corners[:, :2].min(axis=0), corners[:, :2].max(axis=0)
        margin = min(*(com[:2] - lo), *(hi - com[:2]))
        return -floor, min(palms) - floor, rotations, margin, np.ptp(corners[:, 2])


def test_talos_legs_are_mapped_hip_to_ankle_and_locked_at_home_by_default(talos):
    spec, fixed, active = talos
    assert len(spec.legs["left"]) == len(spec.legs["right"]) == 6
    assert fixed.dof == spec.dof and active.dof == spec.dof + 12
    assert active.joint_names[-12:] == spec.leg_joints
    # the active build at its home pose puts every body where the locked build has it
    import mujoco

    d_fixed, d_active = mujoco.MjData(fixed.model), mujoco.MjData(active.model)
    d_fixed.qpos[fixed.qpos_adr] = fixed.home
    d_active.qpos[active.qpos_adr] = active.home
    mujoco.mj_kinematics(fixed.model, d_fixed)
    mujoco.mj_kinematics(active.model, d_active)
    for b in range(1, fixed.model.nbody):
        name = mujoco.mj_id2name(fixed.model, mujoco.mjtObj.mjOBJ_BODY, b)
        other = mujoco.mj_name2id(active.model, mujoco.mjtObj.mjOBJ_BODY, name)
        np.testing.assert_allclose(d_active.xpos[other], d_fixed.xpos[b], atol=1e-12)
    assert active.mass == pytest.approx(fixed.mass, abs=1e-12)


def test_the_reported_squat_is_pinocchios_forward_kinematics(talos, reach):
    spec, _, active = talos
    pin_talos = _Pinocchio(spec, active)
    _, _, home_rot, _, home_spread = pin_talos.measures(active.home)
    for pose in (reach.standing, reach.lowest_pelvis, reach.lowest_palm):
        pelvis, palm, rotations, margin, spread = pin_talos.measures(pose.q)
        assert pelvis == pytest.approx(pose.pelvis_height, abs=1e-9)
        assert palm == pytest.approx(pose.palm_height, abs=1e-9)
        # both soles at one height, tilted as at home (TALOS's half-sitting ankle roll, -0.1 deg)
        assert spread == pytest.approx(home_spread, abs=1e-9)
        for r, r0 in zip(rotations, home_rot, strict=True):
            np.testing.assert_allclose(r, r0, atol=1e-9)  # level: each sole as at home
        assert margin >= reach.margin - 1e-9
        lo, hi = active.joint_range.T
        assert np.all(pose.q >= lo - 1e-12) and np.all(pose.q <= hi + 1e-12)
    assert reach.standing.pelvis_height == pytest.approx(-build_robot(spec).support.floor_z, abs=1e-12)
    assert reach.lowest_pelvis.pelvis_height < reach.standing.pelvis_height - 0.3  # the legs add tens of cm


def test_no_random_flat_squat_goes_lower_than_the_reported_one(talos, reach):
    spec, _, active = talos
    pin_talos = _Pinocchio(spec, active)
    rng = np.random.default_rng(3)
    names = reach.pitch_joints
    idx = [[active.joint_names.index(n) for n in leg] for leg in names]
    lo, hi = active.joint_range.T
    home = active.home
    tried = 0
    for _ in range(300):
        q = home.copy()
        hip, knee = (rng.uniform(lo[idx[0][k]], hi[idx[0][k]]) for k in (0, 1))
        ankle = home[idx[0][2]] - (hip - home[idx[0][0]]) - (knee - home[idx[0][1]])  # TALOS: axes along +y
        if not lo[idx[0][2]] <= ankle <= hi[idx[0][2]]:
            continue
        for leg in idx:
            q[leg] = hip, knee, ankle
        pelvis, palm, _, margin, _ = pin_talos.measures(q)
        if margin < reach.margin:
            continue
        tried += 1
        assert pelvis >= reach.lowest_pelvis.pelvis_height - 2e-3
        assert palm >= reach.lowest_palm.palm_height - 2e-3
    assert tried > 20


def _write(tmp_path: Path, data: dict) -> Path:
    path = tmp_path / "talos_copy.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("edit,key,why", [
    (lambda d: d.update(locked={"leg_left_4_joint": 0.8}), "legs.left[3]", "also under locked"),
    (lambda d: d["legs"]["left"].reverse(), "legs.left[1]", "hip to ankle"),
    (lambda d: d["legs"]["right"].__setitem__(0, "leg_right_9_joint"), "legs.right[0]", "no joint named"),
    (lambda d: d["legs"]["right"].append("arm_right_1_joint"), "legs.right[6]", "already mapped as arms.right[0]"),
    (lambda d: d["legs"].pop("right"), "legs.right", "missing"),
    (lambda d: d["home"].update(leg_left_4_joint=9.0), "home.leg_left_4_joint", "outside the joint's range"),
])
def test_each_legs_mistake_is_one_line_naming_the_key(tmp_path, edit, key, why):
    data = copy.deepcopy(TALOS)
    edit(data)
    path = _write(tmp_path, data)
    with pytest.raises(RobotSpecError) as info:
        load_robot_spec(path)
    message = str(info.value)
    assert "\n" not in message and message.startswith(f"{path}: "), message
    assert f": {key}: " in message and why in message, message


def test_active_legs_on_a_mapping_without_legs_is_one_line():
    with pytest.raises(RobotSpecError, match=r"kist19.yaml: legs: active legs asked"):
        build_robot(load_robot_spec("kist19"), active_legs=True)


def test_robot_check_reports_the_legs_reach(capsys, reach):
    assert main(["robot", "check", "talos"]) == 0
    out = capsys.readouterr().out
    assert f"| active, lowest pelvis | {reach.lowest_pelvis.pelvis_height:.3f} |" in out
    assert f"| locked at home | {reach.standing.pelvis_height:.3f} |" in out
