"""heavylift.sim.world: the floor, the loose plate and the box on its stand, as MJCF."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from heavylift.exceptions import ParameterError
from heavylift.sim.world import ObjectSpec, PlateSpec, add_object, vec_text, world_root


def _compiled(plate: PlateSpec, obj: ObjectSpec | None) -> mujoco.MjModel:
    root, _ = world_root(plate, None)
    add_object(root.find("worldbody"), obj)
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


def test_the_plate_and_the_box_have_their_masses_and_uniform_inertias():
    plate, obj = PlateSpec(radius=0.3, thickness=0.04, mass=12.0, rim_contacts=16), ObjectSpec(mass=8.0, z=0.3)
    model = _compiled(plate, obj)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "plate")
    r, h, m = plate.radius, plate.thickness, plate.mass
    assert model.body_mass[body] == pytest.approx(m)
    assert model.body_inertia[body] == pytest.approx([m * (3 * r * r + h * h) / 12] * 2 + [m * r * r / 2], rel=1e-5)
    box = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "object")
    a, b, c = obj.size
    assert model.body_mass[box] == pytest.approx(8.0)
    assert sorted(model.body_inertia[box]) == pytest.approx(sorted(
        [8.0 * (b * b + c * c) / 12, 8.0 * (a * a + c * c) / 12, 8.0 * (a * a + b * b) / 12]), rel=1e-5)


def test_the_plate_touches_the_floor_at_its_rim_contacts_only():
    plate = PlateSpec(rim_contacts=24)
    model = _compiled(plate, None)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) for g in range(model.ngeom)]
    rims = [g for g, n in enumerate(names) if n.startswith("plate_rim_")]
    disk = names.index("plate_disk")
    assert len(rims) == 24 and model.geom_contype[disk] == 0
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    radial = np.linalg.norm(data.geom_xpos[rims, :2], axis=1)
    assert radial == pytest.approx(plate.radius - min(0.004, plate.thickness / 2), abs=1e-6)  # 6-digit MJCF
    assert "object" not in names  # no box asked for, none added


def test_the_stand_is_narrower_than_the_box_so_the_palms_close_on_the_box():
    obj = ObjectSpec()
    model = _compiled(PlateSpec(), obj)
    stand = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "support")
    half = model.geom_size[stand]
    assert half[1] < obj.size[1] / 2 and half[0] < obj.size[0] / 2
    assert 2 * half[2] == pytest.approx(obj.z - obj.size[2] / 2)  # up to the box's bottom face


def test_bad_parts_are_rejected_and_numbers_are_six_digits():
    with pytest.raises(ParameterError, match="rim_contacts"):
        PlateSpec(rim_contacts=4)
    with pytest.raises(ParameterError, match=r"object\.z"):
        ObjectSpec(z=0.05)
    assert vec_text(0.1234567, 2.0) == "0.123457 2"
