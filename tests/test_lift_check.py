""""Can I lift it?" (heavylift.core.safety.lift_check): the prediction's arithmetic on the controller's
own model, and closed-loop pick-ups that the check sets back down or lets lift."""

import functools
import math

import numpy as np
import pytest

from heavylift.analysis.metrics import summarize
from heavylift.core.control.whole_body import GRAVITY
from heavylift.core.safety.lift_check import LiftCheck, shadow_model, squeeze_lever
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import build_control_loop, run_scenario


@functools.cache
def _parts(name: str):
    return build_control_loop(load_scenario(name))


def _grasp_pose(name: str):
    """The robot's home pose moved by eq. 8's static equilibrium to its palms' grasp targets."""
    parts = _parts(name)
    ctrl = parts.loop.controller
    check = LiftCheck(ctrl, parts.sequencer, 2.0, 0.05, 1.0, 0.02)
    model = shadow_model(ctrl.robot)
    grasp = next(t for t, phase in parts.sequencer.phase_starts() if phase == "grasp")  # the approach's end
    _, pos, _ = parts.sequencer.sample(grasp)
    q = check.equilibrium(model, parts.home, pos["left"].copy(), pos["right"].copy(), 0.0, np.zeros(2))
    return parts, check, model, q, grasp, pos


def _held_pose(name: str):
    """As :func:`_grasp_pose`, with the palms on the box's side faces (the box holds them apart short of
    their grasp targets: the springs squeeze it)."""
    parts, check, model, _, t, pos = _grasp_pose(name)
    half = 0.5 * load_scenario(name).object.size[1]
    faces = {side: pos[side].copy() for side in ("left", "right")}
    for side in faces:
        faces[side][1] = math.copysign(half, pos[side][1] - 0.5 * (pos["left"][1] + pos["right"][1]))
    q = check.equilibrium(model, parts.home, faces["left"], faces["right"], 0.0, np.zeros(2))
    lift = next(start for start, phase in parts.sequencer.phase_starts() if phase == "lift")
    return parts, check, model, q, lift, faces


@pytest.mark.parametrize("name", ["pickup", "pickup_g1", "pickup_talos"])
def test_the_shadow_model_is_the_controllers_and_leaves_it_alone(name):
    parts = _parts(name)
    robot = parts.loop.controller.robot
    robot.update(parts.home, np.zeros(robot.num_joints))
    before = robot.gravity.copy()
    shadow = shadow_model(robot)
    shadow.update(parts.home + 0.1, np.zeros(robot.num_joints))  # its own data: the controller's is untouched
    assert np.array_equal(robot.gravity, before)
    shadow.update(parts.home, np.zeros(robot.num_joints))
    assert shadow.mass == pytest.approx(robot.mass, rel=1e-12)
    assert np.allclose(shadow.gravity, before, rtol=1e-9, atol=1e-9)


@pytest.mark.parametrize("name", ["pickup", "pickup_g1", "pickup_talos"])
def test_the_static_pose_puts_the_palms_on_their_targets(name):
    """Eq. 8's palm springs (kN/m) against a posture spring of a few N·m/rad: the equilibrium pose
    reaches the targets to within 2 cm."""
    _, _, model, _, _, pos = _grasp_pose(name)
    for side in ("left", "right"):
        assert np.linalg.norm(model.palm_position(side) - pos[side]) < 0.02


def test_the_hold_torques_are_gravity_plus_the_load_through_the_palm_jacobians():
    """With no squeeze and the load at the palms' midpoint, τ = g(q) + ½·m·g·Σ J_z: linear in the mass."""
    _, check, model, q, t, _ = _grasp_pose("pickup_talos")
    model.update(q, np.zeros(len(q)))
    none = check._hold_torques(model, 0.0, np.zeros(2))
    assert np.allclose(none, model.gravity)
    one = check._hold_torques(model, 1.0, np.zeros(2))
    jz = model.palm_jacobian["left"][2] + model.palm_jacobian["right"][2]
    assert np.allclose(one - none, 0.5 * GRAVITY * jz, atol=1e-9)
    assert np.allclose(check._hold_torques(model, 3.0, np.zeros(2)) - none, 3.0 * (one - none), atol=1e-9)


def test_the_squeeze_lever_is_the_virtual_work_of_pressing_the_palms_together():
    """A joint step dq moves the palms apart by u·(J_L − J_R)·dq: the squeeze's torque per newton."""
    _, _, model, q, _, _ = _grasp_pose("pickup_g1")
    model.update(q, np.zeros(len(q)))
    lever = squeeze_lever(model)
    span0 = np.linalg.norm((model.palm_position("left") - model.palm_position("right"))[:2])
    dq = 1e-6 * np.sign(lever)
    model.update(q + dq, np.zeros(len(q)))
    span1 = np.linalg.norm((model.palm_position("left") - model.palm_position("right"))[:2])
    assert span1 - span0 == pytest.approx(float(lever @ dq), rel=1e-3)


@pytest.mark.parametrize("name", ["pickup_g1", "pickup_talos"])
def test_a_light_box_passes_and_a_heavy_one_fails_with_the_joint_and_its_limit(name):
    parts, check, _, q, t, _ = _held_pose(name)
    light = check.check(t, q, 0.5, np.array([np.nan, np.nan]))
    assert light.passed and light.predicted_nm <= light.allowed_nm
    heavy = LiftCheck(parts.loop.controller, parts.sequencer, 2.0, 0.05, 1.0, 0.02).check(
        t, q, 20.0, np.array([np.nan, np.nan]))
    assert not heavy.passed and heavy.kind in ("torque", "grip")
    if heavy.kind == "torque":
        assert heavy.predicted_nm > heavy.allowed_nm == pytest.approx(0.95 * heavy.limit_nm)
    else:
        assert heavy.squeeze_need_n == pytest.approx(20.0 * GRAVITY / 2.0)
        assert heavy.squeeze_need_n > heavy.squeeze_pressed_n == pytest.approx(
            min(heavy.squeeze_pressed_n, heavy.squeeze_max_n))
    assert heavy.joint in parts.robot_model.joint_names and heavy.reason().startswith("lift check:")


def test_the_springs_press_their_stiffness_times_how_far_the_targets_lie_past_the_palms():
    """Eq. 8 squeezes with the palm springs alone (grasp.squeeze: springs): at the approach's end the
    palms stand on their approach targets, 0.14 m either side of the box's centre; the grasp targets
    lie 0.06 m from it, 0.08 m further in a side, so each palm's y spring (K_y) pulls K_y·0.08 inwards."""
    parts = _parts("pickup_g1")
    ctrl = parts.loop.controller
    assert ctrl.grip is None
    check = LiftCheck(ctrl, parts.sequencer, 2.0, 0.05, 0.5, 0.02)
    model = shadow_model(ctrl.robot)
    starts = dict((phase, t) for t, phase in reversed(parts.sequencer.phase_starts()))
    _, pos, _ = parts.sequencer.sample(starts["grasp"])  # the approach's end: its targets
    q = check.equilibrium(model, parts.home, pos["left"].copy(), pos["right"].copy(), 0.0, np.zeros(2))
    span = model.palm_position("left")[1] - model.palm_position("right")[1]
    grasp_end = starts["lift"] - 1e-6
    _, target, _ = parts.sequencer.sample(grasp_end)
    depth = 0.5 * (span - (target["left"][1] - target["right"][1]))
    k_y = float(ctrl.tasks.stiffness[ctrl.tasks.position_rows("left")][1])
    assert depth == pytest.approx(0.08, abs=0.02)
    model.update(q, np.zeros(len(q)))
    assert check.pressed_squeeze(model, grasp_end, 2.0, np.zeros(2), math.nan) == pytest.approx(k_y * depth, rel=0.05)


def test_a_load_com_off_the_palms_needs_a_moment_the_pads_cannot_hold():
    parts, check, model, q, t, _ = _held_pose("pickup_g1")
    model.update(q, np.zeros(len(q)))
    mid = 0.5 * (model.palm_position("left") + model.palm_position("right"))  # the palms at q
    centred = check.check(t, q, 2.0, mid[:2].copy())
    off = LiftCheck(parts.loop.controller, parts.sequencer, 2.0, 0.05, 1.0, 0.02).check(
        t, q, 2.0, mid[:2] + np.array([0.15, 0.0]))
    assert centred.pitch_need_nm < 1e-9 < centred.pitch_max_nm
    assert off.pitch_need_nm == pytest.approx(2.0 * GRAVITY * 0.15, rel=1e-6)
    assert not off.passed and off.kind in ("pitch", "torque")


# -- closed loop -------------------------------------------------------------------------------------

@functools.cache
def _summary(name: str, *overrides: str) -> dict:
    result = run_scenario(load_scenario(name, list(overrides)))
    return summarize(result)


def test_the_check_is_on_by_default_and_a_typed_key_turns_it_off():
    assert _parts("pickup_talos").monitor.lift is not None
    off = build_control_loop(load_scenario("pickup_talos", ["safety.lift_check.enabled=false"]))
    assert off.monitor.lift is None


# TALOS's arms cannot finish 4 kg (torque); G1's palm springs press 30 N a side, short of the 43 N the
# grip's friction bound (μ 0.5) needs for 4.4 kg (without the check the box turned 21° in the palms,
# slipped out at 16 s and the plate's rim rose 2.4 mm); kist19's chest cannot finish 40 kg (torque)
@pytest.mark.parametrize(("name", "mass"), [("pickup_talos", 4.0), ("pickup_g1", 5.0), ("pickup", 40.0)])
def test_a_box_the_arms_cannot_finish_is_set_back_down_before_a_sole_lifts_or_it_slips(name, mass):
    s = _summary(name, f"object.mass={mass}")
    check = s["lift_check"]
    assert check is not None and not check["passed"] and check["kind"] in ("torque", "grip", "pitch")
    assert s["aborted"] and not s["success"] and s["reason"].startswith("lift check:")
    assert [f["kind"] for f in s["faults"]] == [f"lift_{check['kind']}"]
    assert not s["tipped"] and s["rim_lift_max_mm"] < 1.0
    # the estimate, never the true mass (TALOS 3.32 of 4 kg, G1 4.37 of 5, kist19 40.22 of 40)
    assert check["mass_kg"] != mass and math.isclose(check["mass_kg"], mass, rel_tol=0.25)
    if check["kind"] == "torque":
        assert check["predicted_Nm"] > check["allowed_Nm"]


@pytest.mark.parametrize("name", ["pickup_talos", "pickup_g1", "pickup"])
def test_the_shipped_pickups_pass_the_check_and_lift(name):
    s = _summary(name)
    check = s["lift_check"]
    assert check is not None and check["passed"] and check["predicted_Nm"] <= check["allowed_Nm"]
    assert s["success"] and not s["aborted"]
    true_mass = load_scenario(name).object.mass
    assert math.isclose(check["mass_kg"], true_mass, rel_tol=0.1)


# -- a plan the arms cannot reach standing -------------------------------------------------------------

FAR_BELOW = ("object.x=0.60", "object.z=0.20", "object.mass=20")  # kist19's Table 1 box, at a humanoid's feet


@pytest.mark.parametrize("name", ["pickup", "pickup_g1", "pickup_talos", "pickup_quick", "experiment"])
def test_every_shipped_plan_keeps_its_static_com_inside_the_support(name):
    parts = _parts(name)
    monitor = parts.monitor
    margin, reach = monitor.settings.zmp_abort_margin_m, monitor.settings.lift_reach_m
    assert monitor.lift.plan_balance(parts.home, lambda x, y: float(monitor.support.margin((x, y))), margin,
                                     reach) is None


def test_a_box_at_the_feet_of_talos_drags_its_static_com_past_the_soles():
    parts = build_control_loop(load_scenario("pickup_talos", list(FAR_BELOW)))
    monitor = parts.monitor
    found = monitor.lift.plan_balance(parts.home, lambda x, y: float(monitor.support.margin((x, y))), 0.0)
    assert found is not None
    when, (x, _, z), margin, _ = found
    assert margin < 0.0 and x == pytest.approx(0.60) and z == pytest.approx(0.20)
    approach_end = next(t for t, phase in parts.sequencer.phase_starts() if phase == "grasp")
    assert when <= approach_end  # refused for the approach already


def test_g1s_arms_fall_half_a_metre_short_of_a_box_at_its_feet():
    parts = build_control_loop(load_scenario("pickup_g1", list(FAR_BELOW)))
    monitor = parts.monitor
    found = monitor.lift.plan_balance(parts.home, lambda x, y: float(monitor.support.margin((x, y))), 0.0, 0.10)
    assert found is not None and found[2] > 0.0 and found[3] > 0.3  # in balance, out of reach


@pytest.mark.parametrize("name", ["pickup_talos", "pickup_g1"])
def test_a_box_at_the_feet_is_refused_before_the_robot_moves_and_it_does_not_tip(name):
    """Issue 27 point 2: before, TALOS's measured-ZMP watch aborted at 2.54 s and the robot fell (30 deg
    at 3.36 s); G1's aborted at 2.01 s with its plate's rim 3.1 mm up. Now the plan is refused at the
    tare's end."""
    s = _summary(name, *FAR_BELOW)
    assert s["aborted"] and [f["kind"] for f in s["faults"]] == ["balance"]
    tare_end = load_scenario(name).estimator.tare_s
    assert "task refused" in s["reason"] and s["faults"][0]["time_s"] <= tare_end + 0.002
    assert not s["tipped"] and s["rim_lift_max_mm"] < 1.0


def test_a_grip_from_the_estimate_is_predicted_with_the_force_the_rule_presses():
    """With ``grasp.squeeze: estimate`` the hold's torques are predicted with the grip rule's
    N = s·m̂·g/(2μ_grip) (raised by a slip as the rule raises it) within the arms' capacity at the
    pose, as the rule caps it — not the least squeeze m̂·g/(2μ) the grip half needs; without a rule,
    with that least squeeze. The squeeze enters linearly, τ − N·lever."""
    parts = build_control_loop(load_scenario("pickup", ["grasp.squeeze=estimate", "grasp.friction=0.5",
                                                         "grasp.safety_factor=1.4"]))
    ctrl = parts.loop.controller
    check = LiftCheck(ctrl, parts.sequencer, 2.0, 0.05, 1.0, 0.02)
    model = shadow_model(ctrl.robot)
    model.update(parts.home, np.zeros(model.num_joints))
    none = np.zeros(2)
    need = 5.0 * GRAVITY / 2.0
    assert check.rule_squeeze(model, 5.0, none, need) == pytest.approx(1.4 * 5.0 * GRAVITY / (2 * 0.5))
    ctrl.grip.factor *= 1.25  # a slip
    assert check.rule_squeeze(model, 5.0, none, need) == pytest.approx(1.75 * 5.0 * GRAVITY / (2 * 0.5))
    assert math.isnan(check.rule_squeeze(model, 5.0, none, math.nan))  # no squeeze
    # a demand past what the arms can press is cut to it: the arm joints then sit at the headroom
    ctrl.grip.factor = 1000.0
    pressed = check.rule_squeeze(model, 5.0, none, need)
    arms = ctrl._arm_joints
    tau = check._hold_torques(model, 5.0, none, pressed)
    headroom = ctrl.grip.settings.torque_headroom
    assert pressed < 1000.0 * 5.0 * GRAVITY / (2 * 0.5)
    assert np.max(np.abs(tau[arms]) / model.torque_limit[arms]) == pytest.approx(headroom, rel=1e-6)
    plain = LiftCheck(_parts("pickup").loop.controller, _parts("pickup").sequencer, 2.0, 0.05, 1.0, 0.02)
    assert plain.rule_squeeze(model, 5.0, none, need) == need
    free = check._hold_torques(model, 5.0, none)
    squeezed = check._hold_torques(model, 5.0, none, 100.0)
    assert np.allclose(free - squeezed, 100.0 * squeeze_lever(model))
