"""Settling a robot on its active legs (:mod:`heavylift.sim.standing`): the start-up hold keeps TALOS
standing where the kinematic hold of a rigid robot lets it fall."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.robots.layout import standing_layout
from heavylift.sim.feet import BASE_FREE
from heavylift.sim.plant import settle_plant
from heavylift.sim.scene import PlateSpec, SceneSpec, build_scene
from heavylift.sim.standing import LegHold


@pytest.fixture(scope="module")
def plant():
    layout = standing_layout("talos")
    scene = build_scene(SceneSpec(plate=PlateSpec(friction=1.0), object=None, robot=layout))
    jid = mujoco.mj_name2id(scene.model, mujoco.mjtObj.mjOBJ_JOINT, BASE_FREE)
    return layout, scene, int(scene.model.jnt_qposadr[jid])


def _start(layout, scene):
    data = mujoco.MjData(scene.model)
    data.qpos[scene.qpos_idx] = layout.built.home
    mujoco.mj_forward(scene.model, data)
    return data


def _tilt(quat):
    return 2 * np.arcsin(min(1.0, np.linalg.norm(quat[1:3])))  # roll and pitch only [rad]


def test_the_hold_settles_the_robot_on_its_soles(plant):
    layout, scene, adr = plant
    data = _start(layout, scene)
    z0 = data.qpos[adr + 2]
    LegHold(scene.model, layout.built, scene.qpos_idx, scene.dof_idx, scene.actuator_idx).settle(
        data, layout.built.home, 0.3)
    assert abs(data.qpos[adr + 2] - z0) < 2e-3  # the soles sink into the soft floor, no more
    assert _tilt(data.qpos[adr + 3:adr + 7]) < 5e-3
    assert np.abs(data.qpos[scene.qpos_idx] - layout.built.home).max() < 0.01
    assert data.time == 0.0 and not data.ctrl.any()
    assert np.abs(data.qvel).max() < 0.05  # at rest


def test_a_kinematic_hold_lets_a_robot_on_active_legs_fall(plant):
    layout, scene, adr = plant
    data = _start(layout, scene)
    z0 = data.qpos[adr + 2]
    settle_plant(scene, data, layout.built.home, powered=True)
    assert z0 - data.qpos[adr + 2] > 0.1 or _tilt(data.qpos[adr + 3:adr + 7]) > 0.2
