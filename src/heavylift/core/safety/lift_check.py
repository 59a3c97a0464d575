""""Can I lift it?": once the first raise has the box's weight on the F/T sensor(s), predict from the
*estimated* mass and load CoM whether the arms can finish the task — the balance half is the
:class:`heavylift.core.safety.guards.BalanceGuard`'s, this is the torque and grip half (after Han, Li
and Chirikjian 2020, who ask a humanoid whether a heavy box is liftable before lifting it).

**Torques.** At every remaining waypoint of the plan (the end of each move still ahead, and the
current pose) the joint torques the hold needs,

    τ = g_rob(q) + Σ_i J_v,iᵀ·(0, 0, s_i·m̂·g) − Σ_i J_ω,iᵀ·(0, ½·m̂·g·Δx, 0)   [N·m]

(s_i the lever share of palm i from the estimated load CoM, Δx the load CoM ahead of the palms'
midpoint), must stay within each joint's limit less ``torque_margin`` of it: the share eq. 8 needs
on top of gravity to track. The palms keep the span they have now (the box holds them apart;
their targets press into it), moved with the targets' midpoint. The pose at a waypoint is eq. 8's
static equilibrium with gravity compensated, J_eᵀ·K·e(q) + K_post·(q_post − q) = 0 (palm springs,
the CoM spring towards the planner's eq. 1/eq. 4 reference with m̂, the posture spring), solved by
Newton steps on a model of its own (the controller's model and data are never touched); a joint that ends on a stop the
load pushes it into has the stop carry that torque.

**Grip.** A box held by squeezing needs a normal force f ≥ m̂·g/(2μ) per palm (μ the friction the
controller assumes of its pads: a lower bound the user knows, never the plant's). What the
controller presses is the palm springs' inward force K·(target − palm) along the palms' span (the
box holds them apart short of their targets), or the grip rule's force for m̂ when it has one
(:mod:`heavylift.core.control.grip`); at most what the arms can press at the current pose, the
largest f for which the hold's torques plus the squeeze's, τ − f·Σ_i J_v,iᵀ·u_i (u_i the palm's
outward normal direction, horizontal), stay within the same reduced limits. The squeeze needed
enters the torques, here and at the waypoints, as the controller will press it: the grip rule's
s·m̂·g/(2μ_grip), capped as the rule caps it, when it squeezes from the estimate, else that least f.
And a load CoM estimated Δx ahead of (or behind) the palms' line loads the pads with a moment
m̂·g·|Δx| about their normal, which only their torsional friction holds, at most 2·μ_t·f with f the
squeeze pressed: past it the box turns in the palms (or it still rests on its support, which the
estimate then sees as a CoM far off the palms).

The weight's split between the palms follows eq. 8's own feed-forward: half each, or the lever
rule about the estimated load CoM's y when the controller uses it (``load_use.lever_split``).

Either failing aborts the lift (the careful abort: the box set back down), with the joint and the
predicted torque against its limit, or the squeeze needed against the squeeze pressed. It is
read-only: no arithmetic of the run changes unless it fires.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import Controller
from heavylift.core.control.whole_body import GRAVITY, orientation_error
from heavylift.core.control.grip import squeeze_bound, squeeze_capacity
from heavylift.core.estimation.load_use import lever_share
from heavylift.core.model import RobotModel, Side
from heavylift.core.planning.com_planners import compensated_reference
from heavylift.core.planning.sequencer import SIDES, TaskSequencer

#: Phases in which the check may run: the first raise.
CHECK_PHASES = frozenset({"lift"})


@dataclass(frozen=True)
class LiftPrediction:
    """What the check predicted, for the log and the summary."""

    passed: bool
    kind: str  #: "torque", "grip" or "" (passed)
    time_s: float
    mass_kg: float  #: the estimate it used
    load_com_xy: tuple[float, float]  #: the estimated load CoM it used [m]
    joint: str  #: the joint nearest its limit (torque), or the one that bounds the squeeze (grip)
    predicted_nm: float  #: its predicted torque [N·m]
    limit_nm: float  #: its limit [N·m]
    allowed_nm: float  #: the limit less the tracking margin [N·m]
    waypoint: tuple[float, float, float]  #: the palms' midpoint where it is predicted [m]
    squeeze_need_n: float  #: per palm [N] (nan without a squeeze grip)
    squeeze_max_n: float  #: per palm, at the current pose [N]
    pitch_need_nm: float = math.nan  #: moment the pads must hold about their normal [N·m]
    pitch_max_nm: float = math.nan  #: what their torsional friction holds at the squeeze pressed [N·m]
    squeeze_pressed_n: float = math.nan  #: per palm, what the controller presses at the current pose [N]

    def as_dict(self) -> dict[str, Any]:
        return {"passed": self.passed, "kind": self.kind, "time_s": self.time_s, "mass_kg": self.mass_kg,
                "load_com_xy_m": list(self.load_com_xy), "joint": self.joint, "predicted_Nm": self.predicted_nm,
                "limit_Nm": self.limit_nm, "allowed_Nm": self.allowed_nm, "waypoint_m": list(self.waypoint),
                "squeeze_need_N": self.squeeze_need_n, "squeeze_max_N": self.squeeze_max_n,
                "pitch_need_Nm": self.pitch_need_nm, "pitch_max_Nm": self.pitch_max_nm,
                "squeeze_pressed_N": self.squeeze_pressed_n}

    def reason(self) -> str:
        """One line for the summary's ``reason``."""
        if self.kind == "torque":
            x, _, z = self.waypoint
            return (f"lift check: holding {self.mass_kg:.2f} kg (estimated) with the palms at x {x:.3f} m, "
                    f"z {z:.3f} m, {self.joint} would need {self.predicted_nm:.2f} N·m of its "
                    f"{self.limit_nm:.2f} N·m limit (at most {self.allowed_nm:.2f} N·m leaves the controller "
                    "its tracking margin): lift aborted, object set back down")
        if self.kind == "pitch":
            return (f"lift check: the estimated load CoM is {self.load_com_xy[0] - self.waypoint[0]:+.3f} m in x from "
                    f"the palms: holding {self.mass_kg:.2f} kg (estimated) there needs {self.pitch_need_nm:.2f} N·m "
                    f"about the pads' normal, their torsional friction holds {self.pitch_max_nm:.2f} N·m: the box "
                    "turns in the palms or still rests on its support; lift aborted, object set back down")
        if self.squeeze_pressed_n < self.squeeze_max_n:
            return (f"lift check: holding {self.mass_kg:.2f} kg (estimated) needs a squeeze of "
                    f"{self.squeeze_need_n:.1f} N per palm, the controller presses {self.squeeze_pressed_n:.1f} N "
                    f"at this pose (the arms could press {self.squeeze_max_n:.1f} N): the box slips; lift aborted, "
                    "object set back down")
        return (f"lift check: holding {self.mass_kg:.2f} kg (estimated) needs a squeeze of "
                f"{self.squeeze_need_n:.1f} N per palm, the arms can press {self.squeeze_max_n:.1f} N at this "
                f"pose ({self.joint} at its limit less the margin): lift aborted, object set back down")


def shadow_model(robot: RobotModel) -> RobotModel:
    """A model of the same robot (same base height, same masses) with its own data [-]."""
    layout = robot.layout
    return RobotModel(robot=layout, base_height=robot.base_height - layout.lift,
                      mass_scale=robot.mass / robot.nominal_mass)


def squeeze_lever(model: RobotModel) -> NDArray[np.float64]:
    """Σ_i J_v,iᵀ·u_i at the model's pose [m]: the joint torques per newton of squeeze, the box pushing
    each palm i outwards along u_i (horizontal, from the other palm) enters as τ − f·(Σ_i J_v,iᵀ·u_i)."""
    left, right = model.palm_position("left"), model.palm_position("right")
    span = np.array([left[0] - right[0], left[1] - right[1], 0.0])
    length = float(np.linalg.norm(span))
    if length < 1e-9:
        return np.zeros(model.num_joints)
    out_left = span / length
    lever: NDArray[np.float64] = (model.palm_jacobian["left"][:3].T @ out_left
                                  - model.palm_jacobian["right"][:3].T @ out_left)
    return lever


def on_stops(tau: NDArray[np.float64], q: NDArray[np.float64], joint_range: NDArray[np.float64],
             tol: float = 1e-6) -> NDArray[np.float64]:
    """The motor's share of the hold torques ``tau`` [N·m] at ``q`` [rad]: a joint resting on a stop
    that the load pushes it into has the stop carry that torque (the 40 kg lift leans its trunk on one)."""
    out = np.array(tau, dtype=float)
    upper = q >= joint_range[:, 1] - tol
    lower = q <= joint_range[:, 0] + tol
    out[upper] = np.maximum(out[upper], 0.0)
    out[lower] = np.minimum(out[lower], 0.0)
    return out


class LiftCheck:
    """The torque and grip halves of "can I lift it?" for one run.

    Args:
        controller: the eq. 8 controller (its model, planner, gains and posture).
        sequencer: the plan: its remaining waypoints are sampled once here.
        holding_kg: estimated mass from which an object counts as held [kg].
        torque_margin: share of each joint's torque limit left to the controller for tracking [-].
        friction: palm-pad friction coefficient the controller assumes (0: no grip check) [-].
        torsion: the pads' torsional friction length: the moment a pad holds about its normal
            per newton of squeeze (MuJoCo's condim-6 torsional coefficient) [m].
        settle_s: the estimate must stay within ``settle_band`` over this long [s].
        settle_band: relative band of a settled estimate [-].
        dt: control period [s].
    """

    def __init__(self, controller: Controller, sequencer: TaskSequencer, holding_kg: float,
                 torque_margin: float, friction: float, torsion: float = 0.0, settle_s: float = 0.5,
                 settle_band: float = 0.05, dt: float = 0.001) -> None:
        self.controller = controller
        self.holding_kg = holding_kg
        self.torque_margin = torque_margin
        self.friction = friction
        self.torsion = torsion
        self.settle_band = settle_band
        self._every = 10
        self._window = np.full(max(2, int(round(settle_s / (dt * self._every)))), np.nan)
        self._n = 0
        self.rotation = {side: np.array(sequencer.rotation[side], dtype=float) for side in SIDES}
        self.sequencer = sequencer
        self.waypoints = self._plan_waypoints(sequencer)
        self.prediction: LiftPrediction | None = None
        self._model: RobotModel | None = None

    @staticmethod
    def _plan_waypoints(sequencer: TaskSequencer) -> list[tuple[float, NDArray[np.float64], NDArray[np.float64]]]:
        """(time [s], left, right [m]) at the end of every segment, and along every circle."""
        times: list[float] = []
        for seg, (start, _) in zip(sequencer.segments, sequencer.phase_starts()):
            if seg.circle is not None:
                times.extend(np.linspace(start, start + seg.circle_span, 17)[1:].tolist())
            times.append(start + seg.duration - 1e-9 if seg.duration > 0 else start)
        out = []
        for t in times:
            _, pos, _ = sequencer.sample(t)
            out.append((t, pos["left"].copy(), pos["right"].copy()))
        return out

    @property
    def done(self) -> bool:
        return self.prediction is not None

    def settled(self, tick: int, m_obj: float) -> bool:
        """Feed the tick's estimate [kg]; True once it has stayed within the band over the window."""
        if tick % self._every:
            return False
        self._window[self._n % len(self._window)] = m_obj
        self._n += 1
        if self._n < len(self._window):
            return False
        lo, hi, mean = float(self._window.min()), float(self._window.max()), float(self._window.mean())
        return mean >= self.holding_kg and hi - lo <= self.settle_band * mean

    def check(self, t: float, q: NDArray[np.float64], m_obj: float, load_xy: NDArray[np.float64],
              squeeze: bool = True, lever: bool = False) -> LiftPrediction:
        """Predict the rest of the plan from time ``t`` [s] at joint positions ``q`` [rad], holding
        ``m_obj`` [kg] with its CoM at ``load_xy`` [m] (its y only with ``lever``: the lever split);
        ``squeeze``: the palms hold it by squeezing (no gripper). Sets and returns :attr:`prediction`."""
        if self._model is None:
            self._model = shadow_model(self.controller.robot)
        model = self._model
        limit = model.torque_limit
        allowed = (1.0 - self.torque_margin) * limit
        model.update(q, np.zeros(len(q)))
        mid = 0.5 * (model.palm_position("left") + model.palm_position("right"))
        mid = mid.copy()
        offset = np.array([load_xy[0] - mid[0], load_xy[1] - mid[1]])
        offset[~np.isfinite(offset)] = 0.0
        if not lever:
            offset[1] = 0.0
        need = m_obj * GRAVITY / (2.0 * self.friction) if squeeze and self.friction > 0 else math.nan
        available, bound = math.inf, -1
        pressed = need
        if math.isfinite(need):
            available, bound = self._squeeze_capacity(model, self._hold_torques(model, m_obj, offset), allowed)
            pressed = min(self.pressed_squeeze(model, t, m_obj, offset, need), available)
        hold_now = self._hold_torques(model, m_obj, offset, self.rule_squeeze(model, m_obj, offset, need))
        worst = (float(np.max(np.abs(hold_now) / allowed)), int(np.argmax(np.abs(hold_now) / allowed)),
                 hold_now, tuple(float(v) for v in mid))
        pose = np.array(q, dtype=float)
        half = 0.5 * (model.palm_position("left") - model.palm_position("right"))  # the box holds them apart
        for when, left, right in self.waypoints:
            if when <= t:
                continue
            centre = 0.5 * (left + right)
            pose = self.equilibrium(model, pose, centre + half, centre - half, m_obj, offset)
            squeeze_there = self.rule_squeeze(model, m_obj, offset, need)
            tau = on_stops(self._hold_torques(model, m_obj, offset, squeeze_there), pose, model.joint_range)
            ratio = np.abs(tau) / allowed
            if float(ratio.max()) > worst[0]:
                here = 0.5 * (left + right)
                worst = (float(ratio.max()), int(np.argmax(ratio)), tau, (float(here[0]), float(here[1]),
                                                                         float(here[2])))
        pitch_need = m_obj * GRAVITY * abs(float(offset[0]))
        pitch_max = 2.0 * self.torsion * pressed if math.isfinite(need) and self.torsion > 0 else math.inf
        names = model.joint_names
        if pressed < need:  # the box slips first: the torques that would squeeze it do not arise
            j = bound
            kind, joint, predicted = "grip", names[j], float(abs(hold_now[j]))
        elif worst[0] > 1.0:
            j = worst[1]
            kind, joint, predicted = "torque", names[j], float(abs(worst[2][j]))
        elif pitch_need > pitch_max:
            j = bound
            kind, joint, predicted = "pitch", names[j], float(abs(hold_now[j]))
        else:
            j = worst[1]
            kind, joint, predicted = "", names[j], float(abs(worst[2][j]))
        waypoint = worst[3] if kind in ("", "torque") else tuple(float(v) for v in mid)
        self.prediction = LiftPrediction(
            passed=kind == "", kind=kind, time_s=t, mass_kg=float(m_obj),
            load_com_xy=(float(mid[0] + offset[0]), float(mid[1] + offset[1])), joint=joint,
            predicted_nm=predicted, limit_nm=float(limit[j]), allowed_nm=float(allowed[j]),
            waypoint=(waypoint[0], waypoint[1], waypoint[2]), squeeze_need_n=need,
            squeeze_max_n=available if math.isfinite(available) else math.nan,
            squeeze_pressed_n=pressed,
            pitch_need_nm=pitch_need, pitch_max_nm=pitch_max if math.isfinite(pitch_max) else math.nan)
        return self.prediction

    def rule_squeeze(self, model: RobotModel, m_obj: float, offset: NDArray[np.float64], need: float) -> float:
        """The squeeze per pad [N] the hold's torques are predicted with at the model's pose (beside
        :meth:`pressed_squeeze`, which the grip half compares with the need): what the
        controller's grip rule presses when it squeezes from the estimate — N = s·m̂·g/(2μ) for
        ``m_obj`` [kg] with its own μ and s (raised by any slip so far), within what the arm joints
        can add to the hold's static torques at their ``grasp.torque_headroom`` of each limit, as the
        rule caps it (:class:`heavylift.core.control.grip.GripRule`,
        :func:`heavylift.core.control.grip.squeeze_capacity`); else ``need``, the least squeeze
        friction needs (the palm springs' squeeze is not modelled). The squeeze loads some joints
        and unloads others (on a forearm hold it unloads the shoulders' abduction), so predicting
        with less than the arms press is no safe side."""
        grip = getattr(self.controller, "grip", None)
        if grip is None or not math.isfinite(need):
            return need
        arms = np.arange(model.layout.spec.arm_joint_count)  # mapped first, as the controller's grip takes them
        static = self._hold_torques(model, m_obj, offset)
        cap = squeeze_capacity(static[arms], -squeeze_lever(model)[arms], model.torque_limit[arms],
                               grip.settings.torque_headroom)
        return float(min(grip.settings.needed_force(m_obj, grip.factor), cap))

    def _hold_torques(self, model: RobotModel, m_obj: float, offset: NDArray[np.float64],
                      squeeze: float = math.nan) -> NDArray[np.float64]:
        """The torques that hold the robot and the load at the model's current pose [N·m], squeezing
        with ``squeeze`` per palm [N] (nan: no squeeze)."""
        left, right = model.palm_position("left"), model.palm_position("right")
        mid = 0.5 * (left + right)
        share = lever_share((mid[0] + offset[0], mid[1] + offset[1]), left, right)
        weight = m_obj * GRAVITY
        tau = np.array(model.gravity, dtype=float)
        pitch = 0.5 * weight * float(offset[0])
        shares: tuple[tuple[Side, float], ...] = (("left", share), ("right", 1.0 - share))
        for side, s in shares:
            jac = model.palm_jacobian[side]
            tau += jac[2] * (s * weight)  # J_vᵀ·(0, 0, s·w): row z of the linear part
            tau -= jac[4] * pitch  # J_ωᵀ·(0, ½·w·Δx, 0): row y of the angular part
        if math.isfinite(squeeze):
            tau -= squeeze * squeeze_lever(model)
        return tau

    def pressed_squeeze(self, model: RobotModel, t: float, m_obj: float, offset: NDArray[np.float64],
                        need: float) -> float:
        """The squeeze per palm [N] the controller presses at the model's pose and plan time ``t`` [s]:
        the grip rule's force for ``m_obj`` [kg] (docs/grasp.md) when it has one, else the palm springs'
        inward force, K·(target − palm) along the palms' span (eq. 8: the box holds the palms apart
        short of their targets)."""
        if getattr(self.controller, "grip", None) is not None:
            return self.rule_squeeze(model, m_obj, offset, need)
        _, target, _ = self.sequencer.sample(t)
        stack = self.controller.tasks
        k = np.array(stack.stiffness, dtype=float)
        left, right = model.palm_position("left"), model.palm_position("right")
        span = np.array([left[0] - right[0], left[1] - right[1], 0.0])
        length = float(np.linalg.norm(span))
        if length < 1e-9:
            return 0.0
        out_left = span / length
        pull_left = k[stack.position_rows("left")] * (target["left"] - left)
        pull_right = k[stack.position_rows("right")] * (target["right"] - right)
        return max(0.5 * float(pull_right @ out_left - pull_left @ out_left), 0.0)

    @staticmethod
    def _squeeze_capacity(model: RobotModel, hold: NDArray[np.float64],
                          allowed: NDArray[np.float64]) -> tuple[float, int]:
        """The largest squeeze per palm [N] at the model's pose, and the joint that bounds it: the
        box pushes each palm outwards, τ(f) = hold − f·lever, within ±allowed
        (:func:`heavylift.core.control.grip.squeeze_bound`)."""
        return squeeze_bound(hold, -squeeze_lever(model), allowed)

    def equilibrium(self, model: RobotModel, q0: NDArray[np.float64], left: NDArray[np.float64],
                    right: NDArray[np.float64], m_obj: float, offset: NDArray[np.float64],
                    iterations: int = 200, max_step: float = 0.05) -> NDArray[np.float64]:
        """Eq. 8's static pose for palm targets ``left``, ``right`` [m] (gravity compensated), from ``q0``
        [rad], by Newton steps of at most ``max_step`` [rad] a joint; the model is left at it."""
        ctrl = self.controller
        stack = ctrl.tasks
        k = np.array(stack.stiffness, dtype=float)
        k_post = float(ctrl.posture_task.stiffness)
        posture = np.array(ctrl.posture, dtype=float)
        lo, hi = model.joint_range[:, 0], model.joint_range[:, 1]
        mid = 0.5 * (left + right)
        com_rows = stack.rows["com"]
        com_target = None
        if ctrl.planner is not None:
            x_t = float(ctrl.planner.x_target(float(mid[0])))
            x_ref = (compensated_reference(x_t, float(mid[0] + offset[0]), m_obj, model.mass)
                     if ctrl.mass_compensation else x_t)
            com_target = np.array([x_ref, 0.0, float(ctrl.z_planner.z_target(float(mid[2])))])
        else:
            k[com_rows] = 0.0
        q = np.array(q0, dtype=float)
        err = np.zeros(stack.size)
        reg = k_post + 1e-3
        for _ in range(iterations):
            model.update(q, np.zeros(len(q)))
            palms: tuple[tuple[Side, NDArray[np.float64]], ...] = (("left", left), ("right", right))
            for side, target in palms:
                err[stack.position_rows(side)] = target - model.palm_position(side)
                err[stack.rotation_rows(side)] = orientation_error(model.palm_rotation(side), self.rotation[side])
            if com_target is not None:
                err[com_rows] = com_target - model.com
            jac = stack.jacobian(model)
            force = jac.T @ (k * err) + k_post * (posture - q)
            # a joint on a stop that the springs push into it stays there (the active set)
            free = ~(((q <= lo) & (force < 0)) | ((q >= hi) & (force > 0)))
            hess = jac.T @ (k[:, None] * jac) + reg * np.eye(len(q))
            step = np.zeros(len(q))
            step[free] = np.linalg.solve(hess[np.ix_(free, free)], force[free])
            biggest = float(np.max(np.abs(step)))
            if biggest > max_step:  # a damped Newton step
                step *= max_step / biggest
            q = np.clip(q + step, lo, hi)
            if float(np.max(np.abs(step))) < 1e-6:
                break
        model.update(q, np.zeros(len(q)))
        return q

    def plan_balance(self, q: NDArray[np.float64], margin_of: Callable[[float, float], float], limit: float,
                     reach: float = math.inf) -> tuple[float, tuple[float, float, float], float, float] | None:
        """Before the motion, with nothing held: eq. 8's static pose at every waypoint of the plan from
        ``q`` [rad]; the first where the robot's CoM, the static ZMP, comes within ``limit`` [m] of the
        support's boundary (``margin_of(x, y)`` [m]), or a palm stays more than ``reach`` [m] short of
        its target in x and z (the squeeze's y is past the box on purpose): (its time [s], the palms'
        midpoint [m], the CoM's margin [m], the palm's shortfall [m]), or None if every one is
        reached in balance. A target the arms cannot reach drags the CoM with them (the palm springs
        outpull the CoM spring), and reaching for it fast rocks the robot: such a plan is refused
        before it moves."""
        if self._model is None:
            self._model = shadow_model(self.controller.robot)
        model = self._model
        pose = np.array(q, dtype=float)
        for when, left, right in self.waypoints:
            pose = self.equilibrium(model, pose, left, right, 0.0, np.zeros(2))
            margin = float(margin_of(float(model.com[0]), float(model.com[1])))
            short = max(float(np.hypot(*(left - model.palm_position("left"))[[0, 2]])),
                        float(np.hypot(*(right - model.palm_position("right"))[[0, 2]])))
            if margin < limit or short > reach:
                centre = 0.5 * (left + right)
                return when, (float(centre[0]), float(centre[1]), float(centre[2])), margin, short
        return None
