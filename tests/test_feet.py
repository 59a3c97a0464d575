"""A robot on its own feet in the plant (heavylift.sim.feet): the soles on the floor, their lift."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from heavylift.robots import build_robot, load_robot_spec
from heavylift.sim.feet import feet_layout, sole_lift_mm, stand_on_feet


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
