"""The measured-ZMP watch (heavylift.core.safety.zmp_watch), the plate's rim lift, the planner margin and
success as the task's own goal (issue 20)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.exceptions import ConfigError
from heavylift.analysis.metrics import rim_lift_mm, summarize
from heavylift.sim.factories import build_controller
from heavylift.sim.runner import run_scenario
from heavylift.core.model import RobotModel
from heavylift.core.estimation.zmp import zmp_from_wrench
from heavylift.core.safety.zmp_watch import ZmpWatch


def watch(**kw):
    args = dict(radius=0.25, sensor_height=0.02, dt=0.001, filter_s=0.02, slow=0.025, pause=0.015, abort=0.0,
                pause_max_s=1.0)
    args.update(kw)
    return ZmpWatch(**args)


def wrench_at(px: float, fz: float = 700.0, h: float = 0.02, fx: float = 5.0) -> np.ndarray:
    """A wrench (F, M at the sensor) whose floor ZMP is at x = px: M_y = −px·F_z − h·F_x."""
    return np.array([fx, 0.0, fz, 0.0, -px * fz - h * fx, 0.0])


def test_the_watch_measures_the_zmp_of_the_wrench_as_the_log_does():
    w = watch()
    rng = np.random.default_rng(3)
    for _ in range(5):
        wrench = np.concatenate([rng.normal(0, 20, 3) + [0, 0, 700], rng.normal(0, 30, 3)])
        w.margin = math.nan  # restart the filter: one sample
        w.measure(wrench)
        zmp = zmp_from_wrench(wrench[:3], wrench[3:], 0.02)
        assert w.margin == pytest.approx(0.25 - float(np.hypot(*zmp)), abs=1e-12)


def test_the_task_slows_in_proportion_pauses_and_resumes_and_the_plan_clock_lags():
    w = watch(pause_max_s=5.0)
    t = 0.0
    assert w.plan_time(0.5) == 0.5  # never slowed: the plan time is t itself
    for margin, expected in ((0.10, 1.0), (0.02, 0.5), (0.01, 0.0), (0.05, 1.0)):
        for _ in range(2000):  # 2 s at each margin: the filter and the slew settle
            t += w.dt
            w.plan_time(t)
            w.measure(wrench_at(0.25 - margin))
            assert w.update(t) is None
        assert w.rate == pytest.approx(expected, abs=1e-9)
    # the lag is what the slow and paused spells cost: 1 s of 2 s at half speed, ~1.95 s paused,
    # 0.5 s of the 1 s ramp back to full speed
    assert w.lag == pytest.approx(3.45, abs=0.1) and w.paused_s > 1.5
    assert w.plan_time(t + w.dt) == pytest.approx(t + w.dt - w.lag)


def test_a_pause_that_does_not_recover_and_a_zmp_at_the_edge_are_unrecoverable():
    w = watch(pause_max_s=0.5)
    why, t = None, 0.0
    while why is None and t < 2.0:
        t += w.dt
        w.measure(wrench_at(0.25 - 0.01))
        why = w.update(t)
    assert why is not None and "paused" in why
    assert 0.5 < t < 0.5 + 0.2 + 0.1  # the slew to 0 (0.2 s), then the 0.5 s pause
    w = watch()
    w.measure(wrench_at(0.251))
    assert "fell to" in (w.update(0.0) or "")


def test_rim_lift_of_a_plate_rocking_on_its_front_edge_is_2r_sin_tilt():
    r, th = 0.25, 0.02
    tilts = np.radians([0.0, 0.1, 0.66, 2.0])
    pos, quat = [], []
    for a in tilts:  # pivot about the front bottom edge (r, 0, 0): the rear rises
        rot = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
        pivot = np.array([r, 0.0, 0.0])
        pos.append(pivot + rot @ (np.array([0.0, 0.0, th / 2]) - pivot))
        quat.append([math.cos(a / 2), 0.0, math.sin(a / 2), 0.0])
    lift = rim_lift_mm(np.array(pos), np.array(quat), r, th)
    # brute force over the rim's bottom points
    phi = np.linspace(0, 2 * np.pi, 3601)
    for k, a in enumerate(tilts):
        rot = np.array([[math.cos(a), 0, math.sin(a)], [0, 1, 0], [-math.sin(a), 0, math.cos(a)]])
        rim = np.stack([r * np.cos(phi), r * np.sin(phi), -th / 2 * np.ones_like(phi)])
        pts = np.array(pos[k])[:, None] + rot @ rim
        assert lift[k] == pytest.approx(1e3 * pts[2].max(), abs=1e-4)
        assert lift[k] == pytest.approx(1e3 * 2 * r * math.sin(a), rel=0.01, abs=1e-6)
    assert lift[2] == pytest.approx(5.76, abs=0.01)  # the 0.66° plate: its rim ≈ 6 mm off the floor


def test_the_planner_keeps_its_margin_inside_the_plate_unless_u_x_is_given():
    for overrides, u_x in (([], 0.23), (["plate.radius=0.18"], 0.16), (["planner.margin=0.05"], 0.20),
                           (["planner.u_x=0.25"], 0.25)):
        config = load_scenario("pickup", overrides)
        assert config.planner.u_x == pytest.approx(u_x)
        ctrl = build_controller(config, RobotModel(base_height=0.02))
        assert ctrl.planner.x_target(10.0) == pytest.approx(u_x)  # eq. 1's bound far out
    with pytest.raises(ConfigError, match=r"planner\.margin"):
        load_scenario("pickup", ["planner.margin=0.3"])


@pytest.mark.parametrize("z", [0.15, 0.35])
def test_a_box_that_starts_high_or_low_succeeds_when_it_reaches_the_target(z):
    config = load_scenario("pickup", [f"object.z={z}"])
    result = run_scenario(config)
    s = summarize(result)
    obj = result.log.arrays()["object_pos"].astype(float)
    target = np.array(s["object_target_m"])
    assert target == pytest.approx([0.20, 0.0, 0.60], abs=1e-9)  # Table 1 row 3's palms' midpoint
    assert np.linalg.norm(obj[-1] - target) == pytest.approx(s["object_target_error_m"], abs=1e-9)
    assert s["object_target_error_m"] <= config.success.target_tolerance_m
    assert s["success"] and not s["rocked"] and s["zmp_margin_min_m"] > 0
    # the rise is whatever the start asks: the high box rises less than the old fixed 0.30 m
    assert s["object_lift_m"] == pytest.approx(obj[-1, 2] - z, abs=0.003)
    assert (s["object_lift_m"] < 0.30) == (z > 0.30)


def test_on_feet_the_watch_measures_the_margin_to_the_nearest_edge_of_the_soles_hull():
    from heavylift.core.estimation.zmp import PolygonSupport

    # the hull of two feet side by side: x from -0.12 to 0.09 m, y from -0.15 to 0.15 m; the
    # combined ankle sensors sit at the base origin, 1.02 m above the floor
    hull = PolygonSupport([[-0.12, -0.15], [0.09, -0.15], [0.09, 0.15], [-0.12, 0.15]])
    h = 1.02
    w = watch(radius=None, support=hull, sensor_height=h)
    for (px, py), expected in (((0.07, 0.10), 0.02),     # 2 cm behind the front edge, 5 cm from the side
                               ((0.0, 0.14), 0.01),      # nearest: the outer side
                               ((0.12, 0.19), -0.05)):   # beyond the front-left corner: 3-4-5
        wrench = np.array([4.0, -3.0, 850.0, 0.0, 0.0, 0.0])
        wrench[4] = -px * wrench[2] - h * wrench[0]       # p_x = −(M_y + h·F_x)/F_z
        wrench[3] = py * wrench[2] + h * wrench[1]        # p_y = (M_x − h·F_y)/F_z
        w.margin = math.nan
        w.measure(wrench)
        assert w.margin == pytest.approx(expected, abs=1e-12)
    assert hull.front_x == pytest.approx(0.09)
    w.margin = -0.05
    assert "support polygon" in w.update(0.0)
