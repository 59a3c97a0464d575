"""Task sequencing: minimum-jerk moves, holds, circles."""

import numpy as np
import pytest

from heavylift.exceptions import ParameterError
import math

from heavylift.core.planning.sequencer import FINGERS_FORWARD, Segment, TaskSequencer, minimum_jerk, rotation_y

START = {"left": np.array([0.3, 0.2, 0.45]), "right": np.array([0.3, -0.2, 0.45])}


def test_minimum_jerk_boundary_values_and_symmetry():
    assert minimum_jerk(0.0) == (0.0, 0.0)
    assert minimum_jerk(1.0) == (1.0, 0.0)
    assert minimum_jerk(0.5)[0] == pytest.approx(0.5)
    assert minimum_jerk(0.5)[1] == pytest.approx(1.875)  # peak speed of the minimum-jerk profile
    for s in np.linspace(0, 1, 11):
        assert minimum_jerk(s)[0] + minimum_jerk(1 - s)[0] == pytest.approx(1.0)


def test_velocity_is_the_derivative_of_position():
    seq = TaskSequencer([Segment("approach", left=(0.6, 0.2, 0.2), right=(0.6, -0.2, 0.2), move=3.0, hold=1.0)], START)
    h = 1e-6
    for t in (0.3, 1.5, 2.7):
        _, _, v = seq.sample(t)
        v = {k: x.copy() for k, x in v.items()}
        p_plus = seq.sample(t + h)[1]["left"].copy()
        p_minus = seq.sample(t - h)[1]["left"].copy()
        assert np.allclose(v["left"], (p_plus - p_minus) / (2 * h), atol=1e-6)


def test_segments_chain_and_hold():
    seq = TaskSequencer([
        Segment("settle", hold=1.0),
        Segment("approach", left=(0.6, 0.2, 0.2), right=(0.6, -0.2, 0.2), move=2.0, hold=0.5),
        Segment("grasp", left=(0.6, -0.15, 0.2), right=(0.6, 0.15, 0.2), move=1.0),
    ], START)
    assert seq.duration == pytest.approx(4.5)
    assert seq.phase_starts() == [(0.0, "settle"), (1.0, "approach"), (3.5, "grasp")]
    phase, p, v = seq.sample(0.5)
    assert phase == "settle" and np.allclose(p["left"], START["left"]) and np.allclose(v["left"], 0)
    phase, p, v = seq.sample(3.2)
    assert phase == "approach" and np.allclose(p["left"], (0.6, 0.2, 0.2)) and np.allclose(v["left"], 0)
    phase, p, _ = seq.sample(10.0)
    assert phase == "grasp" and np.allclose(p["right"], (0.6, 0.15, 0.2))


def test_circle_has_the_right_centre_radius_and_period():
    seg = Segment("circle", circle=(0.5, 0.6, 0.5, 6.0, 2.0, 0.2))
    seq = TaskSequencer([seg], START)
    pts = np.array([seq.sample(t)[1]["left"].copy() for t in np.linspace(0, 6, 61)])
    assert np.allclose(np.hypot(pts[:, 0] - 0.5, pts[:, 2] - 0.6), 0.25)
    assert np.allclose(pts[:, 1], 0.2)
    assert np.allclose(pts[0], pts[-1])
    assert seq.duration == pytest.approx(12.0)


def test_negative_durations_are_rejected():
    with pytest.raises(ParameterError, match="move and hold"):
        Segment("approach", move=-1.0)


def test_rotation_blend_follows_the_shortest_arc() -> None:
    from heavylift.core.planning.sequencer import rotation_blend

    rng = np.random.default_rng(3)
    for _ in range(50):
        a, b = (np.linalg.qr(rng.normal(size=(3, 3)))[0] for _ in range(2))
        a, b = a * np.sign(np.linalg.det(a)), b * np.sign(np.linalg.det(b))
        total = math.acos(min(1.0, (np.trace(a.T @ b) - 1) / 2))
        assert np.allclose(rotation_blend(a, b, 0.0), a, atol=1e-12)
        assert np.allclose(rotation_blend(a, b, 1.0), b, atol=1e-12)
        mid = rotation_blend(a, b, 0.3)
        assert np.allclose(mid.T @ mid, np.eye(3), atol=1e-12)
        travelled = math.acos(min(1.0, (np.trace(a.T @ mid) - 1) / 2))
        assert travelled == pytest.approx(0.3 * total, abs=1e-9)


def test_start_rotation_turns_along_the_first_move() -> None:
    start = {"left": np.array([0.3, 0.2, 0.5]), "right": np.array([0.3, -0.2, 0.5])}
    tilted = rotation_y(-0.3)
    seq = TaskSequencer([Segment("settle", hold=1.0), Segment("approach", left=(0.4, 0.2, 0.5),
                                                             right=(0.4, -0.2, 0.5), move=2.0, hold=1.0)],
                        start, FINGERS_FORWARD, {"left": tilted, "right": tilted})
    seq.sample(0.5)
    assert np.allclose(seq.rotation["left"], tilted, atol=1e-12)  # still at the start in the settle hold
    seq.sample(2.0)  # half way through the approach: the minimum-jerk blend is 1/2
    angle = math.acos(min(1.0, (np.trace(tilted.T @ seq.rotation["right"]) - 1) / 2))
    total = math.acos(min(1.0, (np.trace(tilted.T @ FINGERS_FORWARD) - 1) / 2))
    assert angle == pytest.approx(0.5 * total, abs=1e-9)
    seq.sample(3.5)
    assert np.array_equal(seq.rotation["left"], FINGERS_FORWARD)
