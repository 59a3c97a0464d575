"""The safety layer tick by tick, on synthetic readings (no simulation): every check, limit and
reaction of :class:`heavylift.core.safety.SafetyMonitor`, the balance guard's arithmetic, the slip
detector and the sequencer's way back."""

import math

import numpy as np
import pytest

from heavylift.scenario.load import load_scenario
from heavylift.core.control.whole_body import HandTargets
from heavylift.core.safety import NORMAL, SAFE, SlipDetector
from heavylift.core.planning.sequencer import Segment, TaskSequencer
from heavylift.sim.runner import build_control_loop

ROBOT_WEIGHT = 52.0 * 9.81


class FakeRobot:
    """A driver whose readings the test sets by hand; ``wrench_sequence`` as an F/T driver has."""

    def __init__(self) -> None:
        self.wrench_sequence = 0


@pytest.fixture()
def rig():
    """A pickup controller and its monitor, ticked once at the home pose with nothing held."""
    parts = build_control_loop(load_scenario("pickup"))
    monitor, ctrl = parts.monitor, parts.loop.controller
    q, qdot = parts.home.copy(), np.zeros(19)
    wrench = np.array([0.0, 0.0, ROBOT_WEIGHT, 0.0, 0.0, 0.0])
    state = {"tick": 0, "robot": FakeRobot()}
    rng = np.random.default_rng(7)

    def tick(q=q, qdot=qdot, wrench=wrench, fresh=True, tau=None, noise=2.0, phase="settle", dz=0.0):
        """One tick; a live sensor is never bit-identical twice, so the wrench gets noise [N].
        ``phase`` is the sequencer's label; ``dz`` raises both palm targets [m] (at the fixed
        pose, the palm springs of eq. 8 then push up by 2·k_z·dz)."""
        k = state["tick"]
        robot = state["robot"]
        robot.wrench_sequence += fresh
        reading = np.array(wrench, dtype=float) + (rng.normal(0.0, noise, 6) if noise else 0.0)
        q_use, qdot_use, w_use = monitor.screen(k, k * 0.001, robot, np.array(q), np.array(qdot), reading)
        targets = HandTargets(rotation=parts.sequencer.rotation)
        _, pos, vel = parts.sequencer.sample(k * 0.001)
        targets.position = {side: p + np.array([0.0, 0.0, dz]) for side, p in pos.items()}
        targets.velocity = vel
        monitor.command(k, k * 0.001, phase, targets, 0.0)
        out = ctrl.step(q_use, qdot_use, w_use[2], targets, 0.0)
        out = monitor.torques(k, k * 0.001, q_use, qdot_use, out if tau is None else np.array(tau, dtype=float))
        state["tick"] += 1
        return q_use, qdot_use, w_use, out

    tick()
    return monitor, ctrl, tick, q, wrench


def kinds(monitor):
    return [f.kind for f in monitor.outcome.faults]


def test_clean_readings_pass_through_untouched(rig):
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(200):
        q_use, qdot_use, w_use, tau = tick()
        assert np.array_equal(q_use, q) and not qdot_use.any()
    assert monitor.mode == NORMAL and not monitor.outcome.faults
    assert np.all(np.abs(tau) <= ctrl.robot.torque_limit)


def test_nan_from_the_ft_sensor_is_caught_on_its_tick_and_never_reaches_the_estimate(rig):
    monitor, ctrl, tick, q, wrench = rig
    for k in range(300):  # the palms take 10 kg over 0.2 s
        tick(wrench=wrench + [0, 0, 98.1 * min(1.0, k / 200), 0, 0, 0])
    before = ctrl.estimator.estimate
    bad = wrench.copy()
    bad[2] = np.nan
    _, _, w_use, _ = tick(wrench=bad)
    assert kinds(monitor) == ["ft_nan"] and monitor.mode == SAFE
    assert np.all(np.isfinite(w_use))
    assert ctrl.estimator.frozen and ctrl.estimator.estimate == before


def test_a_dropout_is_a_fault_after_the_stated_ticks_and_a_short_gap_is_not(rig):
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(3):  # a gap shorter than ft.dropout_ticks: held, then resumed
        tick(fresh=False)
        assert ctrl.estimator.frozen
    tick()
    assert not ctrl.estimator.frozen and not monitor.outcome.faults
    n = monitor.settings.ft_dropout_ticks
    for i in range(n):
        tick(fresh=False)
        assert bool(monitor.outcome.faults) == (i == n - 1)
    assert kinds(monitor) == ["ft_dropout"] and monitor.mode == SAFE


def test_a_stuck_sensor_is_caught_and_the_estimate_goes_back_to_before_the_repeats(rig):
    monitor, ctrl, tick, q, wrench = rig
    for k in range(300):  # lifting: the load grows, the estimate follows with its lag
        tick(wrench=wrench + [0, 0, 200.0 * k / 300, 0, 0, 0])
    last = wrench + [0, 0, 200.0, 0, 0, 0] + np.random.default_rng(1).normal(0, 2, 6)
    tick(wrench=last, noise=0)
    good = ctrl.estimator.estimate
    n = monitor.settings.ft_stuck_ticks
    for i in range(n):
        tick(wrench=last, noise=0)
        assert bool(monitor.outcome.faults) == (i == n - 1)
    assert kinds(monitor) == ["ft_stuck"]
    assert ctrl.estimator.estimate == pytest.approx(good, abs=1e-12)


def test_a_bias_step_is_caught_after_it_holds_and_the_estimate_keeps_its_value_from_before(rig):
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(300):
        tick()
    before = ctrl.estimator.estimate
    n = monitor.settings.ft_step_ticks
    for i in range(n):
        tick(wrench=wrench + [0, 0, 80.0, 0, 0, 0])
        assert bool(monitor.outcome.faults) == (i == n - 1)
    assert kinds(monitor) == ["ft_step"] and "+8" in monitor.outcome.faults[0].cause
    assert ctrl.estimator.estimate == pytest.approx(before, abs=1e-12)


def test_a_load_arriving_through_the_palms_while_lifting_is_not_a_bias(rig):
    """The F/T steps +80 N and the palm springs (eq. 8, from the controller's own targets and
    encoders) take up the same 80 N within 50 ms: the object's weight came onto the palms."""
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(300):
        tick(phase="lift")
    k_z = ctrl.gains.hand_stiffness[2]
    spring_before = ctrl.palm_spring_z
    dz_full = 80.0 / (2.0 * k_z)
    for i in range(400):
        tick(wrench=wrench + [0, 0, 80.0, 0, 0, 0], phase="lift", dz=dz_full * min(1.0, i / 50.0))
    assert ctrl.palm_spring_z - spring_before == pytest.approx(80.0, rel=0.02)
    assert not monitor.outcome.faults and monitor.outcome.load_steps == 1
    assert ctrl.estimator.estimate > 6.0  # the estimate took the new load (80 N ≈ 8.2 kg)


def test_a_bias_step_while_lifting_is_caught_when_the_palm_springs_do_not_follow(rig):
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(300):
        tick(phase="lift")
    before = ctrl.estimator.estimate
    window = monitor.settings.ft_step_ticks + int(round(monitor.settings.ft_step_load_window_s / 0.001))
    for i in range(window + 5):  # noqa: B007 - the count is read after the loop
        tick(wrench=wrench + [0, 0, 80.0, 0, 0, 0], phase="lift")
        if monitor.outcome.faults:
            break
    assert kinds(monitor) == ["ft_step"] and "sensor bias" in monitor.outcome.faults[0].cause
    assert i == window  # decided at the end of the load window (counted from the jump), not before
    assert ctrl.estimator.estimate == pytest.approx(before, abs=1e-12)  # set back to before the jump


def test_an_impact_that_rings_down_is_not_a_bias(rig):
    """A joint reaching its stop kicks the base sensor by hundreds of newtons for tens of ms."""
    monitor, ctrl, tick, q, wrench = rig
    for _ in range(50):
        tick()
    for k in range(80):
        kick = 700.0 * math.exp(-k / 15.0) * (1 if k % 2 == 0 or k > 4 else -0.3)
        tick(wrench=wrench + [-0.6 * kick, 0, kick, 0, 0.1 * kick, 0])
    assert not monitor.outcome.faults


def test_encoder_nan_and_jump_are_faults_and_the_bad_joint_keeps_its_last_good_reading(rig):
    monitor, ctrl, tick, q, wrench = rig
    bad = q.copy()
    bad[4] = np.nan
    q_use, qdot_use, _, tau = tick(q=bad)
    assert kinds(monitor) == ["encoder_nan"] and monitor.mode == SAFE
    assert q_use[4] == q[4] and qdot_use[4] == 0.0 and np.all(np.isfinite(tau))
    jumped = q.copy()
    jumped[17] += 0.1  # 0.1 rad in 1 ms is 100 rad/s
    tick(q=jumped)
    assert kinds(monitor) == ["encoder_nan", "encoder_jump"]
    assert monitor.outcome.faults[1].source == "encoder:waist_pitch"


def test_joint_past_its_stop_and_too_fast_are_faults(rig):
    monitor, ctrl, tick, q, wrench = rig
    lo, hi = ctrl.robot.joint_range.T
    leaning = q.copy()
    leaning[18] = hi[18] + 0.01  # on the stop (the 40 kg lift does this): allowed
    q_prev = q.copy()
    for step in np.linspace(0, 1, 400):  # get there slowly, so the reading never jumps
        tick(q=q_prev + step * (leaning - q_prev))
    assert not monitor.outcome.faults
    through = leaning.copy()
    through[18] = hi[18] + monitor.settings.joint_overtravel + 0.005
    for step in np.linspace(0, 1, 10)[1:]:
        tick(q=leaning + step * (through - leaning))
    assert kinds(monitor) == ["joint_position"]
    parts = build_control_loop(load_scenario("pickup"))  # a fresh monitor for the speed limit
    fast = np.zeros(19)
    fast[9] = monitor.settings.joint_velocity + 0.5
    parts.monitor.screen(0, 0.0, FakeRobot(), parts.home, fast, wrench)
    assert [f.kind for f in parts.monitor.outcome.faults] == ["joint_velocity"]


def test_commands_nonfinite_over_the_limit_or_too_steep_are_caught_and_limited(rig):
    monitor, ctrl, tick, q, wrench = rig
    limit = ctrl.robot.torque_limit
    _, _, _, tau0 = tick()
    _, _, _, tau = tick(tau=tau0 + 0.2 * limit)  # a step of 20 % of the limit in 1 ms
    step = monitor.settings.torque_rate * limit * 0.001
    assert np.allclose(np.abs(tau - tau0), step) and monitor.outcome.rate_limited_ticks == 1
    assert not monitor.outcome.faults  # rate limiting is a limit, not a fault
    bad = tau.copy()
    bad[3] = np.nan
    bad[17] = 2 * limit[17]
    out = tick(tau=bad)[3]
    assert kinds(monitor) == ["command_nonfinite", "command_range"] and monitor.mode == SAFE
    assert np.all(np.isfinite(out)) and np.all(np.abs(out) <= limit)


def test_the_safe_state_holds_the_targets_at_rest_and_eps_where_they_were(rig):
    monitor, ctrl, tick, q, wrench = rig
    targets = HandTargets(position={"left": np.array([0.5, 0.2, 0.3]), "right": np.array([0.5, -0.2, 0.3])},
                          velocity={"left": np.ones(3), "right": np.ones(3)})
    monitor.command(5, 0.005, "lift", targets, 0.4)
    monitor.fault(6, 0.006, "ft_nan", "ft", "test")
    for t, moved in ((0.007, 0.01), (0.5, 0.2)):
        targets = HandTargets(position={"left": np.array([0.5 - moved, 0.2, 0.3 + moved]),
                                        "right": np.array([0.5 - moved, -0.2, 0.3 + moved])},
                              velocity={"left": np.ones(3), "right": np.ones(3)})
        phase, eps = monitor.command(7, t, "lift", targets, 1.0)
        assert phase == "safe" and eps == 0.4
        assert np.allclose(targets.position["left"], [0.49, 0.2, 0.31]) and not targets.velocity["left"].any()
    assert not monitor.finished(0.006 + monitor.settings.hold_after_fault_s - 0.01)
    assert monitor.finished(0.006 + monitor.settings.hold_after_fault_s)


def test_balance_guard_arithmetic_follows_eqs_1_3_and_4():
    parts = build_control_loop(load_scenario("pickup"))
    guard = parts.monitor.guard
    ctrl = parts.loop.controller
    u_x = 0.25 - 0.02  # no u_x in pickup.yaml: the plate radius less planner.margin
    assert ctrl.planner.u_x == pytest.approx(u_x)
    x_t = u_x / 2 * (1 + math.tanh((0.6 - 0.56) / 0.14))  # eq. 1 at the grasp
    assert guard.predicted_zmp(0.6, 0.0, 0.0) == pytest.approx(x_t)
    m_rob = ctrl.robot.mass
    # 20 kg: eq. 4's x_ref is reachable, the total CoM sits at the planner's target
    assert guard.predicted_zmp(0.6, 20.0, 0.0) == pytest.approx(x_t)
    # 60 kg: the robot's CoM stops at com_x_min and the box pulls the total CoM out (eq. 3)
    expected = (m_rob * -0.12 + 60.0 * 0.6) / (m_rob + 60.0)
    assert guard.predicted_zmp(0.6, 60.0, 0.0) == pytest.approx(expected)
    assert expected > 0.25  # off the plate even with the robot leaning as far back as it can
    # the heaviest box the guard lets it hold at x 0.6 with a 0.03 m margin: m = 0.22*52 ... ≈ 46.5 kg
    limit = (0.22 * m_rob + 0.12 * m_rob) / (0.6 - 0.22)
    assert 45 < limit < 48
    assert guard.check(12.0, limit - 1.0, 0.6, 0.0) is None
    guard._over = 0
    why = None
    for _ in range(guard.persist_ticks):
        why = guard.check(12.0, limit + 1.0, 0.6, 0.0)
    assert why is not None and "lift aborted" in why


def test_a_planner_made_for_a_larger_plate_is_refused_before_the_reach():
    parts = build_control_loop(load_scenario("pickup", ["plate.radius=0.125", "planner.u_x=0.25"]))
    guard = parts.monitor.guard
    assert guard.x_ahead(0.0) == pytest.approx(0.6, abs=0.01)  # the plan reaches the box
    why = None
    for _ in range(guard.persist_ticks):
        why = guard.check(1.0, 0.0, 0.3, 0.0)
    assert why is not None and "refused" in why and "0.160" in why


def test_slip_is_a_lasting_change_of_the_held_mass_estimate():
    detector = SlipDetector(holding_kg=2.0, fraction=0.15, settle_s=0.5, persist_s=0.25, dt=0.001)
    tick = 0
    for m in np.concatenate([np.linspace(0, 20, 1500), np.full(1000, 20.0)]):  # take the weight, settle
        assert detector.update(tick, float(m)) is None
        tick += 1
    assert detector.held == pytest.approx(20.0, abs=0.1)
    for _ in range(100):  # an impact's bump: 0.1 s above 15 %
        assert detector.update(tick, 24.0) is None
        tick += 1
    for _ in range(500):
        assert detector.update(tick, 20.5) is None
        tick += 1
    found = [detector.update(tick + i, 16.0) for i in range(300)]  # the grip loses 4 kg for good
    first = next(i for i, why in enumerate(found) if why is not None)
    assert first == 249 and "slip" in found[first]


def test_the_way_back_retraces_every_move_to_the_start():
    start = {"left": np.array([0.3, 0.2, 0.45]), "right": np.array([0.3, -0.2, 0.45])}
    seq = TaskSequencer([
        Segment("approach", left=(0.6, 0.2, 0.2), right=(0.6, -0.2, 0.2), move=3.0, hold=1.0),
        Segment("grasp", left=(0.6, -0.15, 0.2), right=(0.6, 0.15, 0.2), move=2.0, hold=1.0),
        Segment("lift", left=(0.6, -0.15, 0.28), right=(0.6, 0.15, 0.28), move=5.0),
    ], start)
    moves = seq.abort(9.5)  # 2.5 s into the lift
    assert [round(m[2], 3) for m in moves] == [9.5, 6.0, 3.0]  # leaves from: now, end of grasp, end of approach
    assert [m[3] for m in moves] == [7.0, 4.0, 0.0]  # returns to: start of lift, of grasp, of approach
    assert moves[0][1] == 2.5  # undoing 2.5 s of lift takes 2.5 s
    lowered = seq.sample(moves[0][0] + moves[0][1])[1]["left"]
    assert np.allclose(lowered, [0.6, -0.15, 0.2])  # back on the support, still squeezing
    released = seq.sample(moves[1][0] + moves[1][1])[1]["left"]
    assert np.allclose(released, [0.6, 0.2, 0.2])  # palms off the faces
    assert seq.sample(seq.duration)[0] == "abort"
    assert np.allclose(seq.sample(seq.duration)[1]["left"], start["left"])
    # the palms' target is continuous where the way back begins
    here = seq.sample(9.5)[1]["left"].copy()
    assert np.allclose(seq.sample(9.501)[1]["left"], here, atol=1e-4)


def test_the_way_back_opens_a_closed_gripper_before_retreating():
    start = {"left": np.array([0.3, 0.3, 0.4]), "right": np.array([0.3, -0.3, 0.4])}
    seq = TaskSequencer([
        Segment("approach", left=(0.6, 0.3, 0.4), right=(0.6, -0.3, 0.4), move=2.0, grip="open"),
        Segment("grasp", hold=1.0, grip="close"),
        Segment("lift", left=(0.4, 0.3, 0.6), right=(0.4, -0.3, 0.6), move=3.0),
    ], start)
    seq.abort(4.0)
    assert seq.grip_command(4.0) is True
    lowered_at = next(t for t in np.arange(4.0, seq.duration, 0.01)
                      if np.allclose(seq.sample(t)[1]["left"], [0.6, 0.3, 0.4]))
    opened_at = next(t for t in np.arange(4.0, seq.duration, 0.01) if seq.grip_command(t) is False)
    assert opened_at >= lowered_at  # open only once the object is back down
    assert seq.grip_command(seq.duration) is False
