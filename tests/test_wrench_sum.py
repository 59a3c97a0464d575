"""Several F/T sensors summed into one wrench (heavylift.core.estimation.wrench_sum): statics by hand, and the
physics of PAL TALOS standing on its own soles in MuJoCo, where the ZMP of the summed ankle
wrenches must be the floor contacts' centre of pressure and their vertical force the weight above
the sensors (the mass estimate's m_rob·g)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.core.estimation.wrench_sum import FtArray, sum_wrenches, zmp_from_wrenches
from heavylift.core.estimation.zmp import PolygonSupport, zmp_from_wrench
from heavylift.exceptions import ParameterError

G = 9.81


def rot_z(angle: float) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def test_two_point_loads_by_hand() -> None:
    # two vertical pushes of 300 N and 100 N at (0.1, 0.1, 0) and (-0.1, -0.1, 0), sensors at those
    # points and turned 90 deg about z: the total is 400 N at the weighted mean, (0.05, 0.05)
    wrenches = np.array([[0, 0, 300.0, 0, 0, 0], [0, 0, 100.0, 0, 0, 0]])
    rotations = np.stack([rot_z(np.pi / 2), rot_z(-np.pi / 2)])
    positions = np.array([[0.1, 0.1, 0.0], [-0.1, -0.1, 0.0]])
    total = sum_wrenches(wrenches, rotations, positions)
    assert total[:3] == pytest.approx([0.0, 0.0, 400.0])
    # M = Σ p × F: x: p_y·F_z = 0.1·300 − 0.1·100 = 20; y: −p_x·F_z = −30 + 10 = −20
    assert total[3:] == pytest.approx([20.0, -20.0, 0.0])
    assert zmp_from_wrenches(wrenches, rotations, positions, 0.0) == pytest.approx([0.05, 0.05])


def test_a_sensor_frame_turns_the_force_and_the_moment() -> None:
    # a sensor turned 90 deg about z reads a force along its x: in the common frame it is along y;
    # its own moment about its x is a moment about the common y
    wrench = np.array([[10.0, 0, 0, 2.0, 0, 0]])
    total = sum_wrenches(wrench, rot_z(np.pi / 2)[None], np.array([[0.0, 0.0, 0.5]]))
    assert total[:3] == pytest.approx([0.0, 10.0, 0.0], abs=1e-12)
    # moment about the origin: R·m = (0, 2, 0) plus p × F = (0, 0, 0.5) × (0, 10, 0) = (−5, 0, 0)
    assert total[3:] == pytest.approx([-5.0, 2.0, 0.0], abs=1e-12)


def test_the_array_combines_as_the_sum_about_its_origin_and_one_sensor_is_itself() -> None:
    rng = np.random.default_rng(4)
    rotations = np.stack([np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(3)])
    positions = rng.normal(size=(3, 3))
    wrenches = rng.normal(size=(3, 6)) * 50
    array = FtArray(rotations, positions)
    assert array.combine(wrenches) == pytest.approx(sum_wrenches(wrenches, rotations, positions), abs=1e-10)
    alone = FtArray(np.eye(3)[None], np.zeros((1, 3)))
    assert alone.combine(wrenches[:1]) == pytest.approx(wrenches[0], abs=1e-14)
    # the moment about another point: M_c = M_0 − c × F
    c = np.array([0.2, -0.1, -1.0])
    about_c = sum_wrenches(wrenches, rotations, positions, c)
    about_0 = array.combine(wrenches)
    assert about_c[3:] == pytest.approx(about_0[3:] - np.cross(c, about_0[:3]), abs=1e-10)


def test_the_zmp_of_the_sum_is_the_plate_formula_at_the_base_height() -> None:
    # carried to the base origin, h above the floor, the plate's zmp_from_wrench gives the same ZMP
    rng = np.random.default_rng(5)
    rotations = np.stack([rot_z(a) for a in rng.uniform(-1, 1, 2)])
    positions = np.array([[0.0, 0.1, -0.9], [0.0, -0.1, -0.9]])
    wrenches = np.column_stack([rng.normal(0, 5, (2, 2)), [400.0, 450.0], rng.normal(0, 10, (2, 3))])
    h = 1.02
    virtual = FtArray(rotations, positions).combine(wrenches)
    assert zmp_from_wrench(virtual[:3], virtual[3:], h) == pytest.approx(
        zmp_from_wrenches(wrenches, rotations, positions, -h), abs=1e-12)


def test_shapes_are_checked() -> None:
    with pytest.raises(ParameterError, match="must agree"):
        sum_wrenches(np.zeros((2, 6)), np.zeros((1, 3, 3)), np.zeros((2, 3)))
    with pytest.raises(ParameterError, match="shape"):
        FtArray(np.eye(3)[None], np.zeros((1, 3))).combine(np.zeros((2, 6)))


# -- physics: TALOS on its own feet ---------------------------------------------------------------


@pytest.fixture(scope="module")
def talos_standing():
    """TALOS at its home pose on the floor, joints held by gravity-compensating torques, at rest."""
    from heavylift.robots import build_robot, load_robot_spec
    from feet_scene import stand_on_feet

    robot = build_robot(load_robot_spec("talos"))
    mj = stand_on_feet(robot, friction=1.0)
    mj.option.timestep = 0.001
    mj.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    model = mj.compile()
    data = mujoco.MjData(model)
    qadr = np.array([model.jnt_qposadr[model.joint(n).id] for n in robot.joint_names])
    dadr = np.array([model.jnt_dofadr[model.joint(n).id] for n in robot.joint_names])
    data.qpos[qadr] = robot.home
    for _ in range(3000):  # 3 s: the soft contacts settle and the base comes to rest
        mujoco.mj_forward(model, data)
        data.qfrc_applied[dadr] = data.qfrc_bias[dadr]  # gravity compensation: the joints hold
        mujoco.mj_step(model, data)
    data.qfrc_applied[dadr] = 0.0
    mujoco.mj_forward(model, data)
    data.qfrc_applied[dadr] = data.qfrc_bias[dadr]
    mujoco.mj_forward(model, data)
    return robot, model, data


def floor_contacts(model, data):
    """Floor contact points [m] and normal forces [N]."""
    floor = model.geom("floor").id
    points, normals = [], []
    for i in range(data.ncon):
        c = data.contact[i]
        if floor in (c.geom1, c.geom2) and c.efc_address >= 0:
            f = np.zeros(6)
            mujoco.mj_contactForce(model, data, i, f)
            points.append(c.pos.copy())
            normals.append(f[0])
    return np.array(points), np.array(normals)


def ankle_readings(robot, model, data):
    """Each ankle sensor's wrench ON the robot above it, in its frame, and its frame in the world.

    MuJoCo's force/torque sensors report what the parent exerts on the site's body (the foot):
    the robot above feels the opposite.
    """
    wrenches, rotations, positions = [], [], []
    for i, (force, torque) in enumerate(robot.ft_sensors):
        wrenches.append(-np.concatenate([data.sensor(force).data, data.sensor(torque).data]))
        site = model.site(f"hl_ft_{i}").id
        rotations.append(data.site_xmat[site].reshape(3, 3).copy())
        positions.append(data.site_xpos[site].copy())
    return np.array(wrenches), np.array(rotations), np.array(positions)


def test_the_robot_is_at_rest_on_both_flat_soles(talos_standing) -> None:
    robot, model, data = talos_standing
    assert np.abs(data.qvel).max() < 1e-6
    assert np.abs(data.qacc).max() < 1e-6
    points, normals = floor_contacts(model, data)
    assert len(points) >= 6 and normals.sum() == pytest.approx(robot.mass * G, rel=1e-8)


def test_summed_vertical_force_is_the_weight_above_the_ankle_sensors(talos_standing) -> None:
    robot, model, data = talos_standing
    wrenches, rotations, positions = ankle_readings(robot, model, data)
    total = sum_wrenches(wrenches, rotations, positions)
    # the robot's mass less its two feet: what the mass estimate of Sec. 3.2 takes as m_rob
    assert total[2] == pytest.approx(robot.mass_above_ft * G, rel=1e-8)
    assert abs(total[0]) < 1e-4 and abs(total[1]) < 1e-4  # static: no net horizontal push


def test_zmp_of_the_summed_ankle_wrenches_is_the_floor_centre_of_pressure(talos_standing) -> None:
    robot, model, data = talos_standing
    points, normals = floor_contacts(model, data)
    cop = normals @ points[:, :2] / normals.sum()
    wrenches, rotations, positions = ankle_readings(robot, model, data)
    zmp_above = zmp_from_wrenches(wrenches, rotations, positions, 0.0)
    # the feet below the sensors rest on the floor with their own weight: add it, and the ZMP of
    # everything the floor holds is the contacts' centre of pressure
    feet = [int(model.site_bodyid[model.site(f"hl_ft_{i}").id]) for i in range(len(robot.ft_sensors))]
    foot_mass = np.array([model.body_subtreemass[b] for b in feet])
    foot_com = np.array([data.subtree_com[b] for b in feet])
    fz_above = sum_wrenches(wrenches, rotations, positions)[2]
    with_feet = (fz_above * zmp_above + G * foot_mass @ foot_com[:, :2]) / (fz_above + G * foot_mass.sum())
    assert with_feet == pytest.approx(cop, abs=1e-9)
    # and the ZMP the controller measures, the robot above the ankles, is within the feet's share
    assert np.linalg.norm(zmp_above - cop) < foot_mass.sum() / robot.mass * 0.15


def test_the_centre_of_pressure_lies_in_the_soles_hull_with_the_margin_its_geometry_gives(talos_standing) -> None:
    robot, model, data = talos_standing
    points, normals = floor_contacts(model, data)
    cop = normals @ points[:, :2] / normals.sum()
    hull = PolygonSupport(robot.support.polygon)
    lo, hi = robot.support.polygon.min(axis=0), robot.support.polygon.max(axis=0)
    # the hull of two side-by-side rectangles is their bounding box: the margin is the nearest side
    expected = min(cop[0] - lo[0], hi[0] - cop[0], cop[1] - lo[1], hi[1] - cop[1])
    assert hull.margin(cop) == pytest.approx(expected, abs=1e-12)
    assert hull.margin(cop) > 0.02
