"""The controller's model of every shipped profile, and the run's wiring of a mapped robot.

Issue 16's "must show": for each shipped profile the controller's own model
(:class:`heavylift.core.model.RobotModel`, built from :func:`heavylift.robots.layout.robot_layout`,
its base lifted to stand on the plate) agrees with Pinocchio loading the same URDF directly with
the locked joints fixed (``buildReducedModel``), to 1e-9 at 20 random poses: palm poses, palm
Jacobians, CoM, CoM Jacobian and gravity torques. kist19 is checked against Pinocchio reading its
MJCF in ``tests/test_pinocchio.py``; here it must come through the layout unchanged.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from heavylift.core.model import RobotModel, layout_for
from kist19_names import JOINT_NAMES, PALM_SITES
from heavylift.core.planning.sequencer import FINGERS_FORWARD, palm_orientation
from heavylift.core.control.whole_body import orientation_error
from heavylift.robots.layout import robot_layout

from pinocchio_reduced import reduced_model

TOL = 1e-9
PLATE = 0.02  #: plate thickness under the robot [m]


@pytest.fixture(scope="module", params=["g1", "talos"])
def pair(request):
    layout = robot_layout(request.param)
    spec = layout.spec
    reduced = reduced_model(spec)
    return layout, RobotModel(robot=layout, base_height=PLATE), reduced


def test_controller_model_agrees_with_pinocchio_at_20_poses(pair):
    layout, ours, pm = pair
    pd = pm.createData()
    cols = np.array([pm.joints[pm.getJointId(n)].idx_v for n in ours.joint_names])
    qidx = np.array([pm.joints[pm.getJointId(n)].idx_q for n in ours.joint_names])
    # Pinocchio's world is the base frame; ours has the base lifted onto the plate
    lift = np.array([0.0, 0.0, ours.base_height])
    moving, fixed = pin.computeTotalMass(pm), pm.inertias[0]  # the welded root and locked legs
    total = moving + fixed.mass
    assert abs(total - ours.mass) < TOL
    lo, hi = np.maximum(ours.joint_range[:, 0], -np.pi), np.minimum(ours.joint_range[:, 1], np.pi)
    worst = dict.fromkeys(["palm_pos", "palm_rot", "palm_jac", "com", "com_jac", "gravity"], 0.0)
    for q in np.random.default_rng(1).uniform(lo, hi, size=(20, ours.num_joints)):
        ours.update(q, np.zeros(ours.num_joints))
        qp = np.zeros(pm.nq)
        qp[qidx] = q
        pin.computeJointJacobians(pm, pd, qp)
        pin.updateFramePlacements(pm, pd)
        for side in ("left", "right"):
            fid = pm.getFrameId(f"palm_{side}")
            jac = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)[:, cols]
            worst["palm_jac"] = max(worst["palm_jac"], np.abs(ours.palm_jacobian[side] - jac).max())
            worst["palm_pos"] = max(worst["palm_pos"],
                                    np.abs(ours.palm_position(side) - lift - pd.oMf[fid].translation).max())
            worst["palm_rot"] = max(worst["palm_rot"], np.abs(ours.palm_rotation(side) - pd.oMf[fid].rotation).max())
        com = (pin.centerOfMass(pm, pd, qp) * moving + fixed.lever * fixed.mass) / total
        jcom = pin.jacobianCenterOfMass(pm, pd, qp)[:, cols] * moving / total
        worst["com"] = max(worst["com"], np.abs(ours.com - lift - com).max())
        worst["com_jac"] = max(worst["com_jac"], np.abs(ours.com_jacobian - jcom).max())
        gravity = pin.computeGeneralizedGravity(pm, pd, qp)[cols]
        worst["gravity"] = max(worst["gravity"], np.abs(ours.gravity - gravity).max())
    assert max(worst.values()) < TOL, worst


def test_the_robot_stands_on_the_plate(pair):
    """A plate goes under a humanoid's soles; feet stand on the floor: the lowest collision point
    of the robot at home is the plate's top face (the base is `lift` above it)."""
    layout, ours, _ = pair
    assert layout.lift > 0.3  # a standing humanoid's pelvis is far above its soles
    assert ours.base_height == pytest.approx(PLATE + layout.lift)


def test_kist19_comes_through_the_layout_unchanged():
    layout = layout_for()
    assert layout.path is not None and layout.built is None  # its MJCF, used as written
    assert layout.joint_names == JOINT_NAMES
    assert dict(layout.palm_sites) == PALM_SITES
    assert layout.lift == 0.0 and layout.ft_sites == ("ft_sensor",)
    for side in ("left", "right"):
        target = palm_orientation(side, layout.palm_finger[side], layout.palm_normal[side])
        assert np.array_equal(target, FINGERS_FORWARD)  # bit for bit: kist19's logs stay identical


def test_g1_home_pose_holds_the_palms_fingers_forward():
    """The paper's task orientation (fingers +x, pads facing along y) transferred through the
    mapping's palm frame: G1's home pose (wrists pitched back as far as the elbows bend) meets it
    to 1 mrad (the URDF's link frames are 0.2 mrad off axis)."""
    layout = robot_layout("g1")
    ours = RobotModel(robot=layout)
    ours.update(ours.home_pose(), np.zeros(ours.num_joints))
    for side, inward in (("left", -1.0), ("right", 1.0)):
        target = palm_orientation(side, layout.palm_finger[side], layout.palm_normal[side])
        assert np.allclose(target @ layout.palm_finger[side], [1.0, 0.0, 0.0])  # fingers forward
        assert np.allclose(target @ layout.palm_normal[side], [0.0, inward, 0.0])  # pads face each other
        assert np.linalg.norm(orientation_error(ours.palm_rotation(side), target)) < 1e-3  # [rad]


def test_a_non_heavylift_model_variant_is_refused():
    from heavylift.exceptions import ModelError

    with pytest.raises(ModelError, match="written for heavylift"):
        robot_layout("g1", layout_for().path)


def test_support_margins_and_reach_of_a_polygon_and_a_plate():
    from heavylift.analysis.metrics import support_margins, support_reach
    from heavylift.robots import SupportRegion

    square = SupportRegion("feet", None, np.array([[-0.1, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.1, 0.2]]), -1.0)
    points = np.array([[0.1, 0.0], [0.25, 0.0], [0.4, 0.0], [0.1, 0.19]])
    assert np.allclose(support_margins(square, points), [0.2, 0.05, -0.1, 0.01])
    assert support_reach(square) == pytest.approx(0.2)  # centre x 0.1 to the front edge at 0.3
    plate = SupportRegion("plate", 0.25, None, None)
    assert np.allclose(support_margins(plate, np.array([[0.0, 0.0], [0.3, 0.4]])), [0.25, -0.25])
    assert support_reach(plate) == 0.25


def test_a_run_folder_names_its_robot(tmp_path):
    from heavylift.scenario.run_folder import run_layout as run_robot

    assert run_robot(tmp_path).name == "kist19"  # no config.yaml: a folder from before robot.spec
    (tmp_path / "config.yaml").write_text("robot: {spec: g1, model: ''}\n", encoding="utf-8")
    assert run_robot(tmp_path).joint_names == robot_layout("g1").joint_names
