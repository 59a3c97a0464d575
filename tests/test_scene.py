"""The plant: a loose plate that stands still, a base F/T sensor that measures the robot's weight."""

import mujoco
import numpy as np
import pytest

from heavylift.exceptions import ParameterError
from heavylift.sim.scene import ObjectSpec, PlateSpec, SceneSpec, build_scene

G = 9.81


def _settle_in_gravity_compensation(scene, robot, seconds):
    data = mujoco.MjData(scene.model)
    data.qpos[scene.qpos_idx] = robot.home_pose()
    tilt_max = 0.0
    for _ in range(int(seconds / scene.model.opt.timestep)):
        q, qdot = data.qpos[scene.qpos_idx], data.qvel[scene.dof_idx]
        robot.update(q, qdot)
        data.ctrl[scene.actuator_idx] = robot.gravity - 2.0 * qdot
        mujoco.mj_step(scene.model, data)
        z_axis = data.xmat[scene.plate_body].reshape(3, 3)[:, 2]
        tilt_max = max(tilt_max, float(np.degrees(np.arccos(np.clip(z_axis[2], -1, 1)))))
    return data, tilt_max


def test_plate_stands_still_with_the_robot_in_gravity_compensation(robot):
    scene = build_scene()
    data, tilt = _settle_in_gravity_compensation(scene, robot, 5.0)
    assert tilt < 0.1
    assert np.linalg.norm(data.qpos[scene.plate_qpos_adr:scene.plate_qpos_adr + 2]) < 1e-3


def test_ft_sensor_measures_robot_weight_and_com(robot):
    scene = build_scene(SceneSpec(object=None))
    data, _ = _settle_in_gravity_compensation(scene, robot, 1.0)
    force = data.sensordata[scene.ft_force_adr:scene.ft_force_adr + 3]
    torque = data.sensordata[scene.ft_torque_adr:scene.ft_torque_adr + 3]
    assert force[2] == pytest.approx(robot.mass * G, rel=1e-3)
    robot.update(data.qpos[scene.qpos_idx], np.zeros(19))
    # at rest the wrench on the robot balances its weight acting at the CoM: M_y = -x_com * F_z
    assert -torque[1] / force[2] == pytest.approx(robot.com[0], abs=1e-3)
    assert torque[0] / force[2] == pytest.approx(robot.com[1], abs=1e-3)


def test_rim_contacts_span_the_plate():
    scene = build_scene(SceneSpec(plate=PlateSpec(radius=0.3, rim_contacts=36)))
    data = mujoco.MjData(scene.model)
    mujoco.mj_forward(scene.model, data)
    rim = scene.model.geom_pos[scene.rim_geoms][:, :2]
    radii = np.linalg.norm(rim, axis=1) + scene.model.geom_size[scene.rim_geoms][:, 0]
    assert len(rim) == 36 and np.allclose(radii, 0.3)
    floor_contacts = [c for c in data.contact[: data.ncon] if scene.floor_geom in (c.geom1, c.geom2)
                      and (c.geom1 in scene.rim_geoms or c.geom2 in scene.rim_geoms)]
    assert len(floor_contacts) == 36


def test_object_rests_on_its_support():
    scene = build_scene(SceneSpec(object=ObjectSpec(mass=20.0, x=0.55, z=0.25)))
    data = mujoco.MjData(scene.model)
    for _ in range(500):
        mujoco.mj_step(scene.model, data)
    adr = scene.object_qpos_adr
    assert np.allclose(data.qpos[adr:adr + 3], [0.55, 0.0, 0.25], atol=1e-3)
    assert scene.model.body_mass[scene.object_body] == pytest.approx(20.0)


@pytest.mark.parametrize("kwargs, name",
                         [({"radius": -0.1}, "plate.radius"), ({"rim_contacts": 3}, "plate.rim_contacts")])
def test_bad_plate_parameters_name_the_field(kwargs, name):
    with pytest.raises(ParameterError, match=name):
        PlateSpec(**kwargs)


def test_object_below_the_floor_is_rejected():
    with pytest.raises(ParameterError, match=r"object\.z"):
        ObjectSpec(z=0.05)
