"""The robot-scaled circles ``circle_g1`` and ``circle_talos`` (issue 18): the paper's Sec. 4.2
circle (``circle``, on kist19) scaled about each robot's shoulder by the ratio of the palms'
reach, and their "near"/"far" split (:func:`heavylift.analysis.metrics.near_far_x`). No run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from heavylift.analysis.metrics import FAR_X_M, NEAR_FAR_DIAMETERS, NEAR_X_M, near_far_x
from heavylift.robots import build_robot, load_robot_spec
from heavylift.robots.envelope import base_height, reach_envelope
from heavylift.scenario.load import load_scenario

#: the YAMLs round the scaled centre, y and diameter to the centimetre [m]
ROUNDING_M = 0.005 + 1e-9


def _circle(name: str):
    config = load_scenario(name)
    (task,) = [t for t in config.tasks if t.circle is not None]
    return config, task.circle


def _shoulder_and_reach(config):
    """The left arm's first joint (world frame [m]) and the palm's farthest reach from it [m],
    as `heavylift robot check` prints it."""
    built = build_robot(load_robot_spec(config.robot.spec))
    env = reach_envelope(built, "left")
    return env.shoulder + [0.0, 0.0, base_height(built, config.plate.thickness)], env.max_radius


@pytest.fixture(scope="module")
def kist19():
    config, circle = _circle("circle")
    shoulder, reach = _shoulder_and_reach(config)
    return np.array([circle.x, circle.y, circle.z]), circle.diameter, shoulder, reach


@pytest.mark.parametrize("robot", ["g1", "talos"])
def test_the_robot_circle_is_kist19s_scaled_about_the_shoulder_by_the_reach(robot, kist19):
    centre_k, diameter_k, shoulder_k, reach_k = kist19
    config, circle = _circle(f"circle_{robot}")
    assert config.robot.spec == robot and not config.object.present
    shoulder, reach = _shoulder_and_reach(config)
    scale = reach / reach_k
    assert scale < 1.0  # both arms reach less than kist19's
    expected = shoulder + scale * (centre_k - shoulder_k)
    centre = np.array([circle.x, circle.y, circle.z])
    assert np.all(np.abs(centre - expected) <= ROUNDING_M)
    assert abs(circle.diameter - scale * diameter_k) <= ROUNDING_M
    # every point of the circle within the palm's reach of the shoulder, the far one at the same
    # fraction of it as kist19's (0.82), within the rounding
    r = circle.diameter / 2
    far = centre + [r, 0.0, 0.0]
    far_k = centre_k + [diameter_k / 2, 0.0, 0.0]
    fraction_k = np.linalg.norm(far_k - shoulder_k) / reach_k
    assert np.linalg.norm(far - shoulder) / reach == pytest.approx(fraction_k, abs=0.02)
    angles = np.linspace(0.0, 2 * np.pi, 73)
    points = centre + r * np.column_stack([np.cos(angles), np.zeros_like(angles), np.sin(angles)])
    assert np.max(np.linalg.norm(points - shoulder, axis=1)) < reach
    # the approach ends at the circle's near point, where the circle starts (both palms)
    approach = next(t for t in config.tasks if t.phase == "approach")
    assert np.allclose(approach.left, [circle.x - r, circle.y, circle.z], atol=1e-9)
    assert np.allclose(approach.right, [circle.x - r, -circle.y, circle.z], atol=1e-9)


def test_the_support_is_the_robots_pickup_support():
    # a circle takes no `pickup:` defaults, so the files set the support the pick-ups use
    for robot in ("g1", "talos"):
        circle, pickup = load_scenario(f"circle_{robot}"), load_scenario(f"pickup_{robot}")
        assert circle.plate == pickup.plate
        assert circle.planner == pickup.planner
        # the gains too (TALOS's softer ones); G1's pick-up differs only by the QP's squeeze band,
        # and G1's circle by the QP's soft palm orientation gains (docs/qp.md, "circle g1")
        # and the QP's effort weight, tuned on the pick-up (docs/qp.md, "Torque effort and CoM weight"),
        # which the circles do not take: their QP runs stay as measured
        own = {"squeeze_deadband": pickup.controller.qp.squeeze_deadband,
               "effort_weight": pickup.controller.qp.effort_weight}
        if robot == "g1":
            own |= {"palm_rot_kp": pickup.controller.qp.palm_rot_kp,
                    "palm_rot_kd": pickup.controller.qp.palm_rot_kd}
            assert circle.controller.qp.palm_rot_kp < pickup.controller.qp.palm_rot_kp
        qp = dataclasses.replace(circle.controller.qp, **own)
        assert dataclasses.replace(circle.controller, qp=qp) == pickup.controller


def test_near_and_far_split_each_circle_at_the_same_fraction_of_its_diameter():
    # the paper's circle keeps its 0.35 / 0.65 m exactly
    assert near_far_x(load_scenario("circle")) == (NEAR_X_M, FAR_X_M)
    for name in ("circle_g1", "circle_talos"):
        config, circle = _circle(name)
        near, far = near_far_x(config)
        assert circle.x - circle.diameter / 2 < near < circle.x < far < circle.x + circle.diameter / 2
        assert (circle.x - near) / circle.diameter == pytest.approx(NEAR_FAR_DIAMETERS)
        assert (far - circle.x) / circle.diameter == pytest.approx(NEAR_FAR_DIAMETERS)
    assert near_far_x(load_scenario("pickup")) == (NEAR_X_M, FAR_X_M)  # no circle
