"""The load estimator against MuJoCo's own physics: a load welded to a palm, the F/T wrench from
inverse dynamics (statics, and a prescribed motion), the estimator on the load-free model."""

import xml.etree.ElementTree as ET

import mujoco
import numpy as np
import pytest

from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.model import DEFAULT_BASE_HEIGHT, RobotModel, actuated_indices, default_robot_path
from kist19_names import BASE_BODY, JOINT_NAMES
from heavylift.exceptions import ParameterError

LOAD_KG = 8.0
DT = 0.001


def _loaded_model(offset=(0.05, 0.06, 0.0)) -> mujoco.MjModel:
    """The shipped robot, base at the plate's top, with a compact load fixed in its left palm body."""
    root = ET.parse(default_robot_path()).getroot()
    palm = root.find(".//body[@name='left_palm']")
    load_pos = " ".join(str(0.0 + v) for v in (offset[0], offset[1], -0.07 + offset[2]))
    load = ET.SubElement(palm, "body", name="load", pos=load_pos)
    ET.SubElement(load, "inertial", pos="0 0 0", mass=str(LOAD_KG), diaginertia="0.002 0.002 0.002")
    model = mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))
    model.body_pos[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)] = (0, 0, DEFAULT_BASE_HEIGHT)
    return model


class _Plant:
    """The F/T wrench of the loaded robot following q(t) exactly (mj_inverse: qacc prescribed)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        self.model, self.data = model, mujoco.MjData(model)
        self.qadr, self.dadr = actuated_indices(model, JOINT_NAMES)
        force = model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "ft_force")]
        torque = model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, "ft_torque")]
        self.adr = np.r_[force:force + 3, torque:torque + 3]
        self.load = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "load")

    def wrench(self, q, qdot, qacc) -> np.ndarray:
        d = self.data
        d.qpos[self.qadr], d.qvel[self.dadr], d.qacc[self.dadr] = q, qdot, qacc
        mujoco.mj_inverse(self.model, d)
        return d.sensordata[self.adr].copy()

    def load_com(self) -> np.ndarray:
        return self.data.xipos[self.load].copy()


@pytest.fixture(scope="module")
def plant() -> _Plant:
    return _Plant(_loaded_model())


def _estimator(momentum: bool = True, robot: RobotModel | None = None) -> LoadEstimator:
    return LoadEstimator(robot or RobotModel(), cutoff_hz=2.0, dt=DT, momentum=momentum)


def _tare(est: LoadEstimator, q, ticks: int = 300) -> None:
    """Tare on the load-free robot's own wrench at pose q."""
    bare = _Plant(mujoco.MjModel.from_xml_path(str(default_robot_path())))
    base_id = mujoco.mj_name2id(bare.model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)
    bare.model.body_pos[base_id] = (0, 0, DEFAULT_BASE_HEIGHT)
    zero = np.zeros(len(q))
    w = bare.wrench(q, zero, zero)
    est.start_tare()
    for _ in range(ticks):
        est.update(q, zero, w)
    est.finish_tare()


def test_static_load_mass_and_com_follow_from_statics(plant):
    est = _estimator()
    q = est.robot.home_pose()
    zero = np.zeros_like(q)
    _tare(est, q)
    assert np.allclose(est.bias, 0.0, atol=1e-6)  # an exact model: nothing to remove
    w = plant.wrench(q, zero, zero)
    truth = plant.load_com()
    # statics alone: ΔF_z = m·g and ΔM = (c − s) × m·g·e_z
    assert w[2] - est.robot_mass * 9.81 == pytest.approx(LOAD_KG * 9.81, rel=1e-9)
    for _ in range(3000):  # 6 time constants of the 2 Hz low-pass
        est.update(q, zero, w)
    assert est.estimate == pytest.approx(LOAD_KG, rel=1e-3)
    assert np.linalg.norm(est.com - truth[:2]) < 1e-4
    # the paper's assumption (the palms' midpoint) is centimetres off for this load
    assert np.linalg.norm(est.midpoint[:2] - truth[:2]) > 0.05


def _motion(q0: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The trunk bows in waist and chest pitch at 1 Hz, 0.15 rad (arms riding along): q, q̇, q̈."""
    w = 2 * np.pi * 1.0
    shape = np.zeros_like(q0)
    shape[17], shape[18] = 0.15, 0.15  # paper order: [left arm 8, right arm 8, trunk 3]
    return q0 + shape * np.sin(w * t), shape * w * np.cos(w * t), -shape * w * w * np.sin(w * t)


def test_momentum_correction_beats_the_static_formula_while_moving():
    # the load at the left palm's centre, 0.2 m off the midpoint along the pitch axis: the trunk's
    # bow moves it as it moves the palms' midpoint, as for a load held between the palms
    plant = _Plant(_loaded_model(offset=(0.0, 0.0, 0.0)))
    robot = RobotModel()
    q0 = robot.home_pose()
    moving, static = _estimator(True, robot), _estimator(False, RobotModel())
    _tare(moving, q0)
    _tare(static, q0)
    mass_err = {True: [], False: []}
    com_err = {True: [], False: []}
    for k in range(4000):
        q, qd, qdd = _motion(q0, k * DT)
        w = plant.wrench(q, qd, qdd)
        truth = plant.load_com()[:2]
        for est in (moving, static):
            est.update(q, qd, w)
            if k >= 1000:  # past the filter's start
                mass_err[est.momentum].append(abs(est.estimate - LOAD_KG))
                com_err[est.momentum].append(np.linalg.norm(est.com - truth))
    worst = {m: max(v) for m, v in mass_err.items()}
    # the robot's own swinging arms load the sensor by many kg: the static formula sees them as load
    assert worst[False] > 0.5
    assert worst[True] < 0.2 * worst[False]
    assert worst[True] < 0.05 * LOAD_KG
    assert np.median(com_err[True]) < 0.5 * np.median(com_err[False])


def test_freeze_holds_through_a_bad_sample_and_past_gives_the_last_good_one(plant):
    est = _estimator()
    q = est.robot.home_pose()
    zero = np.zeros_like(q)
    _tare(est, q)
    w = plant.wrench(q, zero, zero)
    for _ in range(2000):
        est.update(q, zero, w)
    good_mass, good_com = est.estimate, est.com
    est.freeze()
    assert est.frozen
    for _ in range(100):  # a stuck-at-garbage sensor changes nothing while frozen
        assert est.update(q, zero, w * 3.0) == good_mass
    assert np.array_equal(est.com, good_com)
    # the load's first ticks (2000 loaded, 100 frozen ago): the low-pass was still rising
    assert 0.0 < est.past(2047)[0] < est.past(2000)[0] < 0.9 * good_mass
    assert est.past(5000)[0] == 0.0  # further back than kept
    mass_then, com_then = est.past(50)  # a frozen tick repeats the held value
    assert mass_then == good_mass and np.array_equal(com_then, good_com)
    est.freeze(1.5, (0.4, 0.1))
    assert est.estimate == 1.5 and np.allclose(est.com, (0.4, 0.1))
    est.unfreeze()
    est.update(q, zero, w)
    # the filter goes on from its held state: one tick moves it by α of the difference
    assert est.estimate == pytest.approx(good_mass, rel=1e-6)
    est.reset()
    assert est.estimate == 0.0 and not est.frozen
    with pytest.raises(ParameterError):
        est.freeze(-1.0)
    with pytest.raises(ParameterError):
        est.freeze(1.0, (0.1, 0.2, 0.3))


@pytest.mark.parametrize("kwargs", [{"cutoff_hz": 0.0}, {"dt": -1.0}, {"g": float("nan")}, {"min_mass_kg": 0.0}])
def test_bad_parameters_are_refused(kwargs):
    with pytest.raises(ParameterError):
        LoadEstimator(RobotModel(), **kwargs)
