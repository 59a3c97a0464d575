"""ZMP from the CoM (eq. 5), from a wrench, and the support margins."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heavylift.exceptions import ParameterError
from heavylift.core.estimation.zmp import DiskSupport, PolygonSupport, zmp_from_com, zmp_from_wrench

G = 9.81


# --- eq. 5 -----------------------------------------------------------------------------------


def test_zmp_of_a_constant_acceleration_com() -> None:
    # x(t) = x0 + v0 t + a t²/2 at constant height z: x_zmp(t) = x(t) − z·a/g.
    x0, v0, a, z = 0.02, 0.1, 1.5, 0.6
    t = np.linspace(0.0, 0.5, 51)
    x = x0 + v0 * t + 0.5 * a * t**2
    xdd = np.full_like(t, a)
    expected = x0 + v0 * t + 0.5 * a * t**2 - z * a / G
    np.testing.assert_allclose(zmp_from_com(x, z, xdd), expected, rtol=0.0, atol=1e-9)
    assert zmp_from_com(x0, z, a) == pytest.approx(x0 - z * a / G, abs=1e-15)


def test_zmp_from_com_static_and_raised_zmp_plane() -> None:
    assert zmp_from_com(0.1, 0.7, 0.0) == 0.1
    # The lever arm is the CoM height above the ZMP plane.
    assert zmp_from_com(0.0, 0.7, 2.0, z_zmp=0.2) == pytest.approx(-0.5 * 2.0 / G, abs=1e-15)
    assert type(zmp_from_com(0.0, 0.7, 2.0)) is float


def test_zmp_from_com_rejects_bad_gravity() -> None:
    with pytest.raises(ParameterError, match=r"^g must be > 0, got 0\.0$"):
        zmp_from_com(0.0, 0.5, 1.0, g=0.0)


# --- from the sensor wrench ------------------------------------------------------------------


def static_point_mass_wrench(
    m: float, r: tuple[float, float, float], h: float
) -> tuple[np.ndarray, np.ndarray]:
    """Wrench on a resting point mass at r, about the sensor origin (0, 0, h), by hand."""
    force = np.array([0.0, 0.0, m * G])  # balances gravity
    x0, y0, z0 = r
    # M = (r − S) × F = (x0, y0, z0 − h) × (0, 0, mg) = (y0·mg, −x0·mg, 0)
    torque = np.array([y0 * m * G, -x0 * m * G, 0.0])
    return force, torque


@pytest.mark.parametrize("h", [0.0, 0.05, 0.3])
def test_wrench_zmp_of_a_resting_point_mass_is_below_it(h: float) -> None:
    force, torque = static_point_mass_wrench(52.0, (0.07, -0.03, 0.55), h)
    np.testing.assert_allclose(zmp_from_wrench(force, torque, h), [0.07, -0.03], atol=1e-15)


def test_wrench_zmp_with_a_horizontal_force_by_hand() -> None:
    # A pure push F = (10, 0, 500) N through the sensor origin at h = 0.1 m, no moment there.
    # Carried to the floor point P = (p_x, 0, 0), its y-moment is h·F_x + p_x·F_z, which is
    # zero for p_x = −0.1·10/500 = −0.002 m: a forward push puts the ZMP behind.
    np.testing.assert_allclose(
        zmp_from_wrench([10.0, 0.0, 500.0], [0.0, 0.0, 0.0], 0.1), [-0.002, 0.0], atol=1e-15
    )
    # A sideways push F_y = +10 N likewise gives p_y = −0.002 m.
    np.testing.assert_allclose(
        zmp_from_wrench([0.0, 10.0, 500.0], [0.0, 0.0, 0.0], 0.1), [0.0, -0.002], atol=1e-15
    )


@given(
    x0=st.floats(-0.3, 0.3),
    y0=st.floats(-0.3, 0.3),
    z0=st.floats(0.3, 1.2),
    ax=st.floats(-5.0, 5.0),
    ay=st.floats(-5.0, 5.0),
    h=st.floats(0.0, 0.2),
)
def test_wrench_zmp_of_an_accelerating_point_mass_agrees_with_eq5(
    x0: float, y0: float, z0: float, ax: float, ay: float, h: float
) -> None:
    # Newton–Euler about the fixed point S for a point mass m: F = m(a − g_vec) and
    # M = (r − S) × F; eq. 5 then gives the floor ZMP x0 − z0·a/g (and the same in y).
    m = 30.0
    force = np.array([m * ax, m * ay, m * G])
    torque = np.cross([x0, y0, z0 - h], force)
    zmp = zmp_from_wrench(force, torque, h)
    assert zmp[0] == pytest.approx(zmp_from_com(x0, z0, ax), abs=1e-12)
    assert zmp[1] == pytest.approx(zmp_from_com(y0, z0, ay), abs=1e-12)


def test_wrench_zmp_vectorises_over_leading_axes() -> None:
    rng = np.random.default_rng(3)
    force = rng.normal(size=(4, 5, 3)) + [0.0, 0.0, 600.0]
    torque = rng.normal(size=(4, 5, 3))
    batch = zmp_from_wrench(force, torque, 0.08)
    assert batch.shape == (4, 5, 2)
    for i in range(4):
        for j in range(5):
            single = zmp_from_wrench(force[i, j], torque[i, j], 0.08)
            np.testing.assert_allclose(batch[i, j], single, atol=1e-15)


def test_unloaded_plate_gives_nan_not_an_error() -> None:
    assert np.all(np.isnan(zmp_from_wrench([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], 0.1)))
    assert np.all(np.isnan(zmp_from_wrench([0.0, 0.0, -5.0], [0.0, 1.0, 0.0], 0.1)))
    forces = [[0.0, 0.0, 100.0], [0.0, 0.0, 0.0]]
    torques = [[0.0, -10.0, 0.0], [0.0, 1.0, 0.0]]
    batch = zmp_from_wrench(forces, torques, 0.0)
    np.testing.assert_allclose(batch[0], [0.1, 0.0], atol=1e-15)
    assert np.all(np.isnan(batch[1]))


def test_wrench_shape_is_checked() -> None:
    with pytest.raises(ParameterError, match="shape"):
        zmp_from_wrench([0.0, 0.0], [0.0, 0.0, 0.0], 0.1)


# --- support margins -------------------------------------------------------------------------

UNIT_SQUARE = [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)]


def test_square_margin_at_centre_is_half_the_side() -> None:
    assert PolygonSupport(UNIT_SQUARE).margin((0.5, 0.5)) == pytest.approx(0.5, abs=1e-15)


def test_square_margin_inside_outside_and_beyond_a_corner() -> None:
    square = PolygonSupport(UNIT_SQUARE)
    points = np.array([[0.9, 0.5], [1.5, 0.5], [0.5, -0.25], [2.0, 2.0], [1.0, 0.3]])
    expected = [0.1, -0.5, -0.25, -math.sqrt(2.0), 0.0]
    np.testing.assert_allclose(square.margin(points), expected, atol=1e-15)
    np.testing.assert_array_equal(square.contains(points), [True, False, False, False, True])


def test_polygon_orientation_does_not_matter() -> None:
    clockwise = PolygonSupport(UNIT_SQUARE[::-1])
    counter = PolygonSupport(UNIT_SQUARE)
    points = np.random.default_rng(0).uniform(-1.0, 2.0, size=(200, 2))
    np.testing.assert_allclose(clockwise.margin(points), counter.margin(points), atol=1e-15)


def test_regular_64_gon_agrees_with_its_circumscribed_disk() -> None:
    radius = 0.25
    angle = np.linspace(0.0, 2.0 * math.pi, 64, endpoint=False)
    polygon = PolygonSupport(np.column_stack([radius * np.cos(angle), radius * np.sin(angle)]))
    disk = DiskSupport(radius)
    points = np.random.default_rng(1).uniform(-0.4, 0.4, size=(2000, 2))
    # The polygon lies between the disk and the disk shrunk to the apothem R·cos(π/64).
    gap = radius * (1.0 - math.cos(math.pi / 64))
    difference = disk.margin(points) - polygon.margin(points)
    assert np.all(difference >= -1e-12)
    assert np.all(difference <= gap + 1e-12)
    assert gap < 4e-4


def test_disk_margin() -> None:
    disk = DiskSupport(0.25, center=(0.1, -0.05))
    assert disk.margin((0.1, -0.05)) == 0.25
    assert disk.margin((0.1 + 0.3, -0.05)) == pytest.approx(-0.05, abs=1e-15)
    assert disk.margin(np.array([0.1 + 0.15, -0.05 + 0.2])) == pytest.approx(0.0, abs=1e-15)
    batch = disk.margin(np.array([[[0.1, -0.05], [0.5, -0.05]]]))
    assert batch.shape == (1, 2)
    np.testing.assert_allclose(batch, [[0.25, -0.15]], atol=1e-15)
    assert disk.contains((0.2, 0.0)) is True
    assert disk.contains((0.5, 0.5)) is False


def test_single_point_margin_is_a_float() -> None:
    assert type(DiskSupport(0.25).margin((0.1, 0.0))) is float
    assert type(PolygonSupport(UNIT_SQUARE).margin(np.array([0.1, 0.2]))) is float


@pytest.mark.parametrize(
    ("vertices", "message"),
    [
        ([(0.0, 0.0), (1.0, 0.0)], "at least 3"),
        ([(0.0, 0.0), (1.0, 0.0), (2.0, 0.0)], "no area"),
        ([(0.0, 0.0), (1.0, 0.0), (1.0, 0.0), (0.0, 1.0)], "zero length"),
        ([(0.0, 0.0), (2.0, 0.0), (1.0, 0.3), (2.0, 2.0), (0.0, 2.0)], "convex"),
        # A pentagram turns left at every corner but winds twice.
        ([(math.cos(a), math.sin(a)) for a in np.arange(5) * 4 * math.pi / 5], "convex"),
        ([(0.0, 0.0, 0.0), (1.0, 0.0, 0.0), (0.0, 1.0, 0.0)], "shape"),
    ],
)
def test_invalid_polygons_raise(vertices: list, message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        PolygonSupport(vertices)


def test_invalid_disk_raises_naming_the_radius() -> None:
    with pytest.raises(ParameterError, match=r"^radius must be > 0, got -0\.25$"):
        DiskSupport(-0.25)


def test_front_edge_of_a_disk_and_a_polygon() -> None:
    assert DiskSupport(0.25).front_x == 0.25
    assert DiskSupport(0.2, center=(0.05, 0.0)).front_x == pytest.approx(0.25)
    assert PolygonSupport([[-0.1, -0.2], [0.3, -0.1], [0.2, 0.2]]).front_x == pytest.approx(0.3)
