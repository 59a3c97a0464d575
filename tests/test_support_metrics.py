"""heavylift.analysis.support_metrics: eq. 5's ZMP along the logged CoM, support margins, rim lift."""

import math

import numpy as np
import pytest

from heavylift.analysis.support_metrics import GRAVITY, rim_lift_mm, support_margins, support_reach, zmp_from_com_log
from heavylift.robots import SupportRegion


def test_a_plate_rocking_on_its_front_edge_lifts_its_rear_rim_by_2r_sin_tilt():
    r, t, tilt = 0.25, 0.02, math.radians(3.0)
    # rotated about y through its front rim point (r, 0, 0) at the floor: the centre moves with it
    pivot = np.array([r, 0.0, 0.0])
    rest = np.array([0.0, 0.0, t / 2])
    rot = np.array([[math.cos(tilt), 0, math.sin(tilt)], [0, 1, 0], [-math.sin(tilt), 0, math.cos(tilt)]])
    centre = pivot + rot @ (rest - pivot)
    quat = np.array([[1.0, 0, 0, 0], [math.cos(tilt / 2), 0, math.sin(tilt / 2), 0]])
    lift = rim_lift_mm(np.array([rest, centre]), quat, r, t)
    assert lift[0] == 0.0 and lift[1] == pytest.approx(1e3 * 2 * r * math.sin(tilt), rel=1e-9)


def test_support_margins_of_a_disk_and_a_polygon():
    disk = SupportRegion("plate", 0.25, None, None)
    pts = np.array([[0.0, 0.0], [0.2, 0.0], [0.3, 0.0]])
    assert support_margins(disk, pts) == pytest.approx([0.25, 0.05, -0.05])
    assert support_reach(disk) == 0.25
    square = SupportRegion("feet", None, np.array([[-0.1, -0.1], [0.1, -0.1], [0.1, 0.1], [-0.1, 0.1]]), -0.8)
    assert support_margins(square, np.array([[0.0, 0.0], [0.08, 0.0]])) == pytest.approx([0.1, 0.02])
    assert support_reach(square) == pytest.approx(0.1)


def test_the_zmp_of_a_still_com_is_its_x_and_of_an_accelerating_one_leads_by_z_over_g():
    n, dt, a, z = 400, 0.001, 0.5, 0.8
    t = np.arange(n) * dt
    x = 0.5 * a * t**2
    log = {"mass_estimate": np.zeros(n), "com": np.column_stack([x, np.zeros(n), np.full(n, z)]),
           "x_obj": np.zeros(n), "z_obj": np.zeros(n)}
    zmp = zmp_from_com_log(log, dt, robot_mass=30.0)
    inner = slice(50, n - 50)  # away from the edges of the gradient and the smoothing window
    assert zmp[inner] == pytest.approx(x[inner] - z / GRAVITY * a, abs=1e-9)
