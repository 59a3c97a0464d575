"""heavylift.core.recorder: the tick's observer writes what the tick read, sent and computed."""

from types import SimpleNamespace

import numpy as np

from heavylift.core.control.whole_body import HandTargets
from heavylift.core.model import RobotModel
from kist19_names import JOINT_NAMES
from heavylift.core.recorder import LogRecorder, Tick
from heavylift.core.estimation.zmp import zmp_from_wrench
from heavylift.io.runlog import RunLog


def test_a_tick_is_written_into_its_row_and_a_new_phase_is_named():
    n = len(JOINT_NAMES)
    robot = RobotModel()
    robot.update(robot.home_pose(), np.zeros(n))
    ctrl = SimpleNamespace(robot=robot, com_target=np.array([0.1, 0.6]), com_reference_x=0.05,
                           com_desired=np.array([0.04, 0.0, 0.6]), x_obj=0.5, z_obj=0.3, mass_estimate=12.5,
                           load_estimator=SimpleNamespace(estimate=11.5, com=np.array([0.52, 0.01])),
                           palm_force_z=np.array([70.0, 50.0]), squeeze=np.array([60.0, 140.0, 55.0]))
    log = RunLog(4, ["settle"], n)
    rec = LogRecorder(log, sensor_height=0.02)
    targets = HandTargets(position={"left": np.array([0.5, 0.2, 0.3]), "right": np.array([0.5, -0.2, 0.3])},
                          velocity={"left": np.zeros(3), "right": np.zeros(3)})
    wrench = np.array([0.0, 0.0, 600.0, 0.0, -30.0, 0.0])  # M_y = -30 N·m over F_z 600 N
    q, tau = np.linspace(-0.1, 0.1, n), np.arange(n, dtype=float)
    i = rec.record(Tick(0.25, 0.2, "safe", q, np.zeros(n), tau, wrench, True, targets),
                   SimpleNamespace(), ctrl, SimpleNamespace(mode=2, fault_count=1))
    assert i == 0 and log.phases == ["settle", "safe"] and log.data["phase"][0] == 1
    assert np.array_equal(log.data["q"][0], q) and np.array_equal(log.data["tau"][0], tau.astype(np.float32))
    assert np.array_equal(log.data["palm_target"][0, 1], np.float32([0.5, -0.2, 0.3]))
    assert log.data["mass_estimate"][0] == 12.5 and log.data["grip"][0] == 1 and log.data["ft_sequence"][0] == -1
    # the F/T ZMP is the wrench's centre of pressure on the floor (heavylift.core.estimation.zmp), derived at the end
    rec.finish()
    assert np.array_equal(log.data["zmp_ft"][0], np.float32(zmp_from_wrench(wrench[:3], wrench[3:], 0.02)))
    assert abs(log.data["zmp_ft"][0, 0]) == np.float32(0.05)  # |M_y| / F_z with no F_x
    # issue 19's channels: the load estimator's mass and CoM, the palms' commanded vertical forces
    assert log.data["load_mass_estimate"][0] == 11.5
    assert np.array_equal(log.data["load_com_estimate"][0], np.float32([0.52, 0.01]))
    assert np.array_equal(log.data["palm_force_z"][0], np.float32([70.0, 50.0]))
    # the grip rule's squeeze: demand, the arms' capacity, applied [N]
    assert np.array_equal(log.data["squeeze"][0], [60.0, 140.0, 55.0])
    assert log.data["safety_mode"][0] == 2 and log.data["fault_count"][0] == 1


def test_the_zmp_derived_after_the_run_has_the_bits_of_the_per_tick_formula():
    """zmp_ft is filled by finish() over all rows at once: each row equals zmp_from_wrench of its
    wrench bit for bit, NaN where F_z <= 0 or unreadable (issue 17: the log stays bit-identical)."""
    from heavylift.core.recorder import zmp_ft_rows

    rng = np.random.default_rng(3)
    ft = rng.normal(0.0, 1.0, (2000, 6)) * np.array([30.0, 30.0, 400.0, 20.0, 20.0, 5.0])
    ft[:, 2] += 300.0  # mostly loaded, a tail of F_z <= 0
    ft[5, 2], ft[6, 2], ft[7, 4] = 0.0, np.nan, np.nan
    rows = zmp_ft_rows(ft, 0.02)
    for f, got in zip(ft, rows):
        want = zmp_from_wrench(f[:3], f[3:], 0.02)
        assert np.array_equal(got, want, equal_nan=True)
        assert np.isnan(want).any() or got.tobytes() == want.tobytes()  # finite: the same bits
    assert np.isnan(rows[5]).all() and np.isnan(rows[6]).all() and np.isnan(rows[7, 0]) and not np.isnan(rows[7, 1])
    assert (ft[:, 2] <= 0).sum() > 10 and np.isfinite(rows[ft[:, 2] > 0]).sum() > 3000
