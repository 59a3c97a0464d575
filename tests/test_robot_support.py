"""Support regions: the convex hull and the signed distance to its boundary."""

import numpy as np
import pytest

from heavylift.robots.support import SupportRegion, convex_hull


def test_hull_is_counter_clockwise_and_holds_every_point():
    pts = np.random.default_rng(0).normal(size=(200, 2))
    hull = convex_hull(pts)
    edges = np.roll(hull, -1, axis=0) - hull
    assert 0.5 * np.sum(hull[:, 0] * np.roll(hull[:, 1], -1) - np.roll(hull[:, 0], -1) * hull[:, 1]) > 0
    region = SupportRegion("feet", None, hull, -1.0)
    assert min(region.margin(p) for p in pts) > -1e-12
    assert len(hull) < len(pts) and np.all(np.linalg.norm(edges, axis=1) > 0)


def test_margin_of_a_rectangle_and_a_disk():
    corners = np.array([[-0.1, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.1, 0.2]])
    rect = SupportRegion("feet", None, convex_hull(corners), -1.0)
    assert rect.front_edge_x == pytest.approx(0.3)
    assert rect.margin(np.array([0.1, 0.0])) == pytest.approx(0.2)   # nearest edges: x = -0.1, 0.3, y = ±0.2
    assert rect.margin(np.array([0.25, 0.0])) == pytest.approx(0.05)
    assert rect.margin(np.array([0.6, 0.6])) == pytest.approx(-0.5)  # to the corner (0.3, 0.2)
    disk = SupportRegion("plate", 0.25, None, None)
    assert disk.front_edge_x == 0.25 and disk.margin(np.array([0.0, 0.3])) == pytest.approx(-0.05)
