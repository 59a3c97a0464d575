"""A robot on its own feet in the plant (heavylift.sim.feet): the soles on the floor, their lift."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.robots import build_robot, load_robot_spec
from heavylift.sim.feet import feet_layout, sole_lift_mm
from feet_scene import stand_on_feet


@pytest.fixture(scope="module")
def talos():
    return build_robot(load_robot_spec("talos"))


def test_the_soles_rest_on_the_floor_and_span_the_support_polygon(talos) -> None:
    layout = feet_layout(talos)
    corners = np.vstack(layout.corners)
    # at the locked pose every sole corner lies in one plane, the base's height below it
    assert corners[:, 2] + layout.base_height == pytest.approx(np.zeros(len(corners)), abs=2e-3)
    assert corners[:, :2].max(axis=0) == pytest.approx(talos.support.polygon.max(axis=0), abs=1e-12)
    assert corners[:, :2].min(axis=0) == pytest.approx(talos.support.polygon.min(axis=0), abs=1e-12)
    model = stand_on_feet(talos, friction=1.0).compile()
    data = mujoco.MjData(model)
    data.qpos[:3] = [0.0, 0.0, layout.base_height]
    mujoco.mj_forward(model, data)
    for body in layout.sole_bodies:
        g = model.geom(f"hl_sole_{body}").id
        bottom = data.geom_xpos[g] - data.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g, 2]
        assert abs(bottom[2]) < 2e-3  # the sole boxes' bottom faces on the floor (z = 0)
    # only the soles touch the floor
    floor = model.geom("floor").id
    touching = {model.geom(c.geom2 if c.geom1 == floor else c.geom1).name for c in data.contact[: data.ncon]
                if floor in (c.geom1, c.geom2)}
    assert touching <= {f"hl_sole_{b}" for b in layout.sole_bodies}


def test_a_robot_rocking_onto_its_toes_lifts_its_heels_by_length_times_sin_tilt(talos) -> None:
    layout = feet_layout(talos)
    corners = np.vstack(layout.corners)
    toe, heel = corners[:, 0].max(), corners[:, 0].min()
    # pitch the whole robot by θ about +y through the toes' line on the floor: the heels rise
    theta = np.radians([0.0, 0.5, 2.0])
    pivot = np.array([toe, 0.0, 0.0])
    base0 = np.array([0.0, 0.0, layout.base_height])
    pos, quat = [], []
    for th in theta:
        rot = np.array([[np.cos(th), 0.0, np.sin(th)], [0.0, 1.0, 0.0], [-np.sin(th), 0.0, np.cos(th)]])
        pos.append(pivot + rot @ (base0 - pivot))
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, rot.ravel())
        quat.append(q)
    lift = sole_lift_mm(np.array(pos), np.array(quat), layout)
    assert lift[0] == 0.0
    # the heel corners, (toe − heel) behind the pivot and (nearly) on the floor, rise by (toe − heel)·sin θ
    assert lift[1:] == pytest.approx(1e3 * (toe - heel) * np.sin(theta[1:]), rel=1e-2)


def test_the_plant_stands_talos_on_its_soles_and_the_ankle_sensors_sum_to_the_weight_above_them() -> None:
    from heavylift.core.estimation.zmp import zmp_from_wrench
    from heavylift.scenario.load import load_scenario
    from heavylift.sim.factories import scene_spec
    from heavylift.sim.feet import AnkleFtSensors, sole_geoms
    from heavylift.sim.plant import floor_centre_of_pressure, floor_rim_pairs
    from heavylift.sim.scene import build_scene

    config = load_scenario("pickup_talos")
    scene = build_scene(scene_spec(config))
    model = scene.model
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "plate") < 0  # no plate on feet
    layout = scene.spec.layout()
    built = layout.built
    assert scene.plate_body == model.body(built.spec.base).id  # the base stands for the plate
    data = mujoco.MjData(model)
    data.qpos[scene.qpos_idx] = built.home
    for _ in range(2000):  # joints held by gravity compensation: the robot comes to rest on its soles
        mujoco.mj_forward(model, data)
        data.qfrc_applied[scene.dof_idx] = data.qfrc_bias[scene.dof_idx]
        mujoco.mj_step(model, data)
    mujoco.mj_forward(model, data)
    sensors = AnkleFtSensors(model, built, noise_std=0.0, bias_z=0.0, rng=np.random.default_rng(0))
    wrench = sensors.read(data)
    assert wrench[2] == pytest.approx(built.mass_above_ft * 9.81, rel=1e-5)
    # the summed wrench's ZMP at the base's height is the floor contacts' centre of pressure, to
    # within the feet's own weight (1.6 kg each, near the soles' centres)
    assert set(scene.rim_geoms.tolist()) == set(sole_geoms(model).tolist())  # the soles stand for the rim
    cop = np.array(floor_centre_of_pressure(data, floor_rim_pairs(scene)))
    base = data.xpos[scene.plate_body]
    zmp = zmp_from_wrench(wrench[:3], wrench[3:], float(base[2]))
    assert np.linalg.norm(zmp + base[:2] - cop) < 5e-3


def test_on_feet_the_planner_bound_is_the_soles_front_edge_and_the_estimate_weighs_above_the_ankles() -> None:
    from heavylift.core.model import RobotModel
    from heavylift.core.estimation.zmp import PolygonSupport
    from heavylift.scenario.load import load_scenario
    from heavylift.sim.factories import robot_of, sensed_mass, support_of, support_shape

    config = load_scenario("pickup_talos")
    region = support_of(config)
    shape = support_shape(region)
    assert isinstance(shape, PolygonSupport) and shape.front_x == pytest.approx(region.polygon[:, 0].max())
    assert config.planner.u_x == pytest.approx(shape.front_x - config.planner.margin)  # resolved at load
    model = RobotModel(base_height=0.0, robot=robot_of(config))
    built = robot_of(config).built
    assert sensed_mass(model) == pytest.approx(built.mass_above_ft, rel=1e-12)
    assert sensed_mass(model) < model.mass


def test_soles_given_as_bare_body_names_stand_on_their_collision_geoms(tmp_path) -> None:
    """What robot check accepts, run runs: a sole named by its body alone gets the box of its
    collision geoms' footprint, in the support region and in the plant alike."""
    import yaml

    from heavylift.robots import shipped_profiles

    data = yaml.safe_load(shipped_profiles()["talos"].read_text())
    data.pop("pickup")
    data["support"]["soles"] = ["leg_left_6_link", "leg_right_6_link"]
    path = tmp_path / "talos_bare_soles.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    robot = build_robot(load_robot_spec(path))
    assert [s.body for s in robot.soles] == ["leg_left_6_link", "leg_right_6_link"]
    assert all(s.size is not None and s.size[0] > 0.1 and s.size[1] > 0.05 for s in robot.soles)  # a foot's footprint
    layout = feet_layout(robot)
    corners = np.vstack(layout.corners)
    assert corners[:, :2].max(axis=0) == pytest.approx(robot.support.polygon.max(axis=0), abs=1e-12)
    assert corners[:, :2].min(axis=0) == pytest.approx(robot.support.polygon.min(axis=0), abs=1e-12)
    model = stand_on_feet(robot, friction=1.0).compile()
    d = mujoco.MjData(model)
    d.qpos[:3] = [0.0, 0.0, layout.base_height]
    mujoco.mj_forward(model, d)
    for body in layout.sole_bodies:
        g = model.geom(f"hl_sole_{body}").id
        bottom = d.geom_xpos[g] - d.geom_xmat[g].reshape(3, 3)[:, 2] * model.geom_size[g, 2]
        assert abs(bottom[2]) < 2e-3  # on the floor
        # every collision geom of the foot lies above the sole plane: the box is its lowest face
        foot = model.body(body).id
        for h in range(model.ngeom):
            if model.geom_bodyid[h] == foot and h != g and model.geom_contype[h]:
                assert d.geom_xpos[h][2] > -2e-3


def test_a_sole_body_without_collision_geoms_is_one_line_naming_the_mapping_and_key(tmp_path, capsys) -> None:
    import yaml

    from heavylift.cli.main import main
    from heavylift.robots import shipped_profiles

    data = yaml.safe_load(shipped_profiles()["talos"].read_text())
    data["support"]["soles"] = ["left_sole_link", "right_sole_link"]  # frames: no collision geom
    path = tmp_path / "talos_frames.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    assert main(["run", "pickup_talos", "--robot", str(path), "--out", str(tmp_path / "run")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert f"{path}: support.soles: " in err and "left_sole_link" in err
    assert err.count(".yaml") == 1 and ".urdf" not in err  # one file, not the scenario's and the model's too
    assert not (tmp_path / "run").exists()
