"""The safety layer between the controller and the actuators: checks, limits, a safe state, aborts.

:class:`SafetyMonitor` sits in the control loop (:mod:`heavylift.core.loop`) at three points of every
tick, and sees only what the controller sees (encoders, the base F/T wrench, its own model):

1. **Sensors in** (:meth:`SafetyMonitor.screen`), before the controller uses them: non-finite or
   implausible encoder readings (out of the joint's range, a jump faster than any joint moves);
   joint position and velocity limits; the F/T sensor's dropout (its sample counter
   ``wrench_sequence`` stops), stuck value (every channel repeats itself), NaN, out-of-range
   values and sudden steps (a bias). A bad F/T sample never reaches the mass estimator: the
   estimate freezes at its last good value (for a stuck sensor, the value before the repeats).
2. **Targets** (:meth:`SafetyMonitor.command`): in the safe state the palm targets freeze where
   they were at the fault (the springs keep their squeeze and their share of the weight), their
   velocities are zero and ε of eq. 8 holds its value.
3. **Torques out** (:meth:`SafetyMonitor.torques`): non-finite or out-of-range commands are
   faults; in the safe state extra joint damping is added; torques are saturated at the
   actuator limits and their rate is limited. Then the balance guard and the slip detector
   look at the tick's estimate.

Any fault switches to the **safe state**: eq. 8 holding the frozen targets, i.e. gravity
compensation of robot and (estimated) object, joint damping, and the palms holding their pose.
An infeasible lift (:class:`BalanceGuard`) or a slip (:class:`SlipDetector`) instead starts a
careful **abort**: the sequencer retraces the plan (lower the object onto its support, release,
retreat; :meth:`heavylift.core.planning.sequencer.TaskSequencer.abort`). Every event is recorded as a
:class:`FaultRecord` (tick, time, kind, source, cause).
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import Controller
from heavylift.core.control.whole_body import HandTargets
from heavylift.core.safety.faults import Fault
from heavylift.core.safety.guards import BalanceGuard, SlipDetector
from heavylift.core.safety.lift_check import CHECK_PHASES, LiftCheck
from heavylift.core.safety.modes import (
    ABORTING,
    NORMAL,
    SAFE,
    SAFE_PHASE,
    FaultRecord,
    SafetyOutcome,
    SafetySettings,
)
from heavylift.core.safety.screens import SensorScreens
from heavylift.core.planning.sequencer import SIDES, TaskSequencer, minimum_jerk
from heavylift.core.estimation.zmp import DiskSupport, SupportShape
from heavylift.core.safety.zmp_watch import ZmpWatch
from heavylift.exceptions import ParameterError

# ufunc reductions called directly: ndarray.max/.all/.any go through a Python wrapper
# (numpy._core._methods) that costs more than the reduction of a 3- to 19-vector itself
_all = np.logical_and.reduce
_any = np.logical_or.reduce


class SafetyMonitor(SensorScreens):
    """The safety layer of one run; plugs into :class:`heavylift.core.loop.ControlLoop` as its supervisor.

    Args:
        settings: thresholds and switches.
        controller: the eq. 8 controller (its model, estimator and planner).
        sequencer: the plan; aborted through :meth:`~heavylift.core.planning.sequencer.TaskSequencer.abort`.
        epsilon: ε of eq. 8 against plan time (the loop's schedule), retraced on an abort.
        radius: plate radius [m] for the balance guard (the support disk), unless ``support`` is given.
        watch_from_s: the balance guard and the slip detector start at this time [s] (the end of
            the F/T tare: before it the mass estimate means nothing).
        sensor_height: height of the (combined) F/T sensor above the floor [m].
        support: the support region (:class:`heavylift.core.estimation.zmp.PolygonSupport` for a robot on
            its feet): the balance guard's limit is its front edge, the ZMP watch's margin the
            distance to its boundary.
    """

    def __init__(self, settings: SafetySettings, controller: Controller, sequencer: TaskSequencer,
                 epsilon: Callable[[float], float], radius: float | None = None, watch_from_s: float = 0.0,
                 sensor_height: float = 0.0, support: SupportShape | None = None) -> None:
        if support is None:
            if radius is None:
                raise ParameterError("SafetyMonitor needs a radius or a support region")
            support = DiskSupport(radius)
        self.support = support
        self.settings = settings
        self.watch_from_s = watch_from_s
        self.controller = controller
        self.sequencer = sequencer
        self._epsilon = epsilon
        robot = controller.robot
        self._dt = controller.dt
        self._lo, self._hi = robot.joint_range[:, 0].copy(), robot.joint_range[:, 1].copy()
        self._limit = robot.torque_limit.copy()
        #: the robot's joints in the paper's order, for the messages
        self.joint_names: tuple[str, ...] = robot.joint_names
        self._rate_step = settings.torque_rate * self._limit * self._dt
        self._limit_tol = self._limit * (1.0 + 1e-9)  # the range test's bound, computed once [N·m]
        self.guard = (BalanceGuard(controller, sequencer, support.front_x, settings.balance_margin, settings.com_x_min,
                                   settings.holding_kg, int(round(settings.balance_persist_s / self._dt)),
                                   region=None if isinstance(support, DiskSupport) else support.describe())
                      if settings.balance else None)
        #: the measured-ZMP watch and the plan clock (heavylift.core.safety.zmp_watch)
        self.watch = (ZmpWatch(radius, sensor_height, self._dt, settings.zmp_filter_s, settings.zmp_slow_margin_m,
                               settings.zmp_pause_margin_m, settings.zmp_abort_margin_m, settings.pause_max_s,
                               support=support)
                      if settings.balance and settings.zmp_watch else None)
        self._tp = 0.0  # plan time of the tick [s]
        self._phase = ""
        self.slip = (SlipDetector(settings.holding_kg, settings.slip_fraction, settings.slip_settle_s,
                                  settings.slip_persist_s, self._dt) if settings.slip else None)
        #: "can I lift it?" (heavylift.core.safety.lift_check): once, when the first raise has the weight
        self.lift = (LiftCheck(controller, sequencer, settings.holding_kg, settings.lift_torque_margin,
                               settings.lift_friction, settings.lift_torsion_m, settings.slip_settle_s, dt=self._dt)
                     if settings.lift_check else None)
        self._plan_checked = False
        self._squeezed = not any(seg.grip is not None for seg in sequencer.segments)  # palms only, no gripper
        self.mode = NORMAL
        self.outcome = SafetyOutcome()
        self._recorded: set[tuple[str, str]] = set()
        self._init_screens(settings, len(self._lo))
        # safe state and abort
        self._safe_since = math.inf
        self._held: dict[str, NDArray[np.float64]] | None = None
        self._held_eps = 0.0
        self._still = {side: np.zeros(3) for side in SIDES}
        self._eps = 0.0
        self._eps_abort = 0.0
        self._moves: list[tuple[float, float, float, float]] = []
        self._tau_prev: NDArray[np.float64] | None = None
        self._tau_before: NDArray[np.float64] | None = None  # the torques sent the tick before _tau_prev

    # -- events ---------------------------------------------------------------------------------

    def _record(self, tick: int, t: float, kind: str, source: str, cause: str) -> bool:
        if (kind, source) in self._recorded:
            return False
        self._recorded.add((kind, source))
        self.outcome.faults.append(FaultRecord(tick, t, kind, source, cause))
        if self.outcome.reason is None:
            self.outcome.reason = f"{kind} ({source}) at {t:.3f} s: {cause}"
        return True

    def fault(self, tick: int, t: float, kind: str, source: str, cause: str) -> None:
        """Record a fault and enter the safe state (if not already in it)."""
        if self._record(tick, t, kind, source, cause) and self.mode != SAFE:
            self.mode = SAFE
            self._safe_since = t
            if not self.controller.estimator.frozen:
                self.controller.estimator.freeze()

    def abort(self, tick: int, t: float, kind: str, cause: str) -> None:
        """Record why, and retrace the plan back to its start (lower, release, retreat)."""
        self._record(tick, t, kind, kind, cause)
        self.outcome.reason = cause
        self.outcome.aborted = True
        self.mode = ABORTING
        if self.watch is not None:
            self.watch.release()
        s = self.settings
        self._moves = self.sequencer.abort(self._tp, min_move=s.abort_min_move_s, pause=s.abort_pause_s)
        self._eps_abort = self._eps

    @property
    def fault_count(self) -> int:
        """Events recorded so far."""
        return len(self.outcome.faults)

    def finished(self, t: float) -> bool:
        """Whether a simulated run has nothing more to show at time ``t`` [s]."""
        if self.mode == SAFE:
            return t >= self._safe_since + self.settings.hold_after_fault_s
        if self.mode == ABORTING:
            return self._tp >= self.sequencer.duration
        return False

    def plan_time(self, t: float) -> float:
        """The plan (sequencer) time of the tick at time ``t`` [s]: behind ``t`` by what slowing down
        and pausing cost (:class:`heavylift.core.safety.zmp_watch.ZmpWatch`); ``t`` itself if never slowed."""
        watch = self.watch
        if watch is None:
            self._tp = t
        elif self.mode == NORMAL:
            self._tp = watch.plan_time(t)
        else:
            self._tp = t - watch.lag if watch.lag else t
        return self._tp

    @property
    def plan_lag(self) -> float:
        """Plan time lost so far to slowing down and pausing [s]."""
        return self.watch.lag if self.watch is not None else 0.0

    @property
    def plan_rate(self) -> float:
        """Rate of the plan clock this tick [-] (1: full speed, 0: paused)."""
        return self.watch.rate if self.watch is not None and self.mode == NORMAL else 1.0

    # -- 2. targets -----------------------------------------------------------------------------

    def command(self, tick: int, t: float, phase: str, targets: HandTargets, epsilon: float) -> tuple[str, float]:
        """The tick's palm targets (changed in place) and ε; returns the phase label and ε."""
        self._phase = phase
        if self.mode == SAFE:
            if self._held is None:
                self._held = {side: np.array(targets.position[side], dtype=float) for side in SIDES}
                self._held_eps = self._eps
            targets.position = self._held
            targets.velocity = self._still
            return SAFE_PHASE, self._held_eps
        if self.mode == ABORTING:
            epsilon = self._abort_epsilon(self._tp)
        self._eps = epsilon
        return phase, epsilon

    def _abort_epsilon(self, t: float) -> float:
        """ε retraced along the way back: the plan's ε at the plan time each point returns to."""
        for start, duration, leave, reach in self._moves:
            if t < start:
                return self._epsilon(leave)
            if t <= start + duration:
                blend = minimum_jerk((t - start) / duration)[0]
                return self._epsilon(leave + (reach - leave) * blend)
        return self._epsilon(self._moves[-1][3]) if self._moves else self._eps_abort

    # -- 3. torques out -------------------------------------------------------------------------

    def torques(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
                tau: NDArray[np.float64]) -> NDArray[np.float64]:
        """Check, limit and return the torques to send [N·m]; then watch balance and grasp."""
        s = self.settings
        out = np.array(tau, dtype=float)
        # one test for the common tick: finite and within the limits (NaN fails the comparison)
        plain = bool(_all(np.abs(out) <= self._limit_tol))
        finite = np.isfinite(out) if not plain else None
        if finite is not None and not finite.all():
            j = int(np.flatnonzero(~finite)[0])
            self.fault(tick, t, "command_nonfinite", "command", f"{self.joint_names[j]} commanded {out[j]} N·m")
            gravity = self.controller.robot.gravity
            out[~finite] = np.where(np.isfinite(gravity), gravity, 0.0)[~finite]
        over = np.abs(out) > self._limit_tol if not plain else None
        if over is not None and over.any():
            j = int(np.flatnonzero(over)[0])
            self.fault(tick, t, "command_range", "command",
                       f"{self.joint_names[j]} commanded {out[j]:.1f} N·m, beyond its {self._limit[j]:.0f} N·m limit")
        if self.mode == SAFE and s.safe_damping > 0:
            out -= s.safe_damping * qdot
        if self._enc_failed_any and self._tau_prev is not None:
            # feedback on a reading that no longer moves means nothing: keep the joint's last torque
            out[self._enc_failed] = self._tau_prev[self._enc_failed]
        if not plain or self.mode == SAFE:
            np.clip(out, -self._limit, self._limit, out=out)
        if self._tau_prev is not None:
            delta = out - self._tau_prev
            if _any(np.abs(delta) > self._rate_step):
                out = self._tau_prev + np.clip(delta, -self._rate_step, self._rate_step)
                self.outcome.rate_limited_ticks += 1
        self._tau_before = self._tau_prev
        self._tau_prev = out
        m_obj = self.controller.mass_estimate
        self._estimates[tick % len(self._estimates)] = m_obj
        self._springs[tick % len(self._springs)] = self.controller.palm_spring_z
        if self.mode == NORMAL and t >= self.watch_from_s:
            self._watch(tick, t, m_obj)
        return out

    def _check_plan(self, tick: int, t: float) -> None:
        """Once, at the tare's end: refuse a plan whose static poses (empty-handed) put the CoM past the
        measured-ZMP watch's abort margin from the support's edge, or leave a palm out of reach
        (:meth:`LiftCheck.plan_balance`): the watch would abort there, with the targets still pulling."""
        self._plan_checked = True
        if self.lift is None or self.guard is None or self.controller.planner is None:
            return
        limit, reach = self.settings.zmp_abort_margin_m, self.settings.lift_reach_m
        found = self.lift.plan_balance(self.controller.robot.q, lambda x, y: float(self.support.margin((x, y))),
                                       limit, reach)
        if found is None:
            return
        when, (x, y, z), margin, short = found
        where = (f"with the palms at x {x:.3f} m, y {y:.3f} m, z {z:.3f} m (the plan at {when:.1f} s) "
                 "eq. 8's static pose")
        if margin < limit:
            why = (f"{where} puts the robot's CoM {margin:+.3f} m from the edge of {self.support.describe()} "
                   f"(it keeps {limit:.3f} m)")
        else:
            why = f"{where} leaves a palm {short:.3f} m short of its target (reach tolerance {reach:.3f} m)"
        self.abort(tick, t, "balance", f"balance guard: {why}: the arms cannot reach there standing; task refused")

    def _watch(self, tick: int, t: float, m_obj: float) -> None:
        ctrl = self.controller
        if not self._plan_checked:
            self._check_plan(tick, t)
            if self.mode != NORMAL:
                return
        if self.watch is not None:
            why = self.watch.update(t)
            if why is not None:
                self.abort(tick, t, "balance", why)
                return
        if self.guard is not None:
            why = self.guard.check(self._tp, m_obj, ctrl.x_obj, float(ctrl.robot.com[0]))
            if why is not None:
                self.abort(tick, t, "balance", why)
                return
        if self.slip is not None and not ctrl.estimator.frozen:
            why = self.slip.update(tick, m_obj)
            if why is not None:
                self.abort(tick, t, "slip", why)
                return
        lift = self.lift
        if (lift is not None and not lift.done and self._phase in CHECK_PHASES and not ctrl.estimator.frozen
                and lift.settled(tick, m_obj)):
            self._check_lift(tick, t, m_obj)

    def _check_lift(self, tick: int, t: float, m_obj: float) -> None:
        """"Can I lift it?" with the settled estimate: abort with the reason if the arms cannot finish."""
        assert self.lift is not None
        ctrl = self.controller
        load = ctrl.load_estimator
        com = load.com if load is not None else None
        load_xy = np.array([np.nan, np.nan]) if com is None else np.array([com[0], com[1]], dtype=float)
        found = self.lift.check(self._tp, ctrl.robot.q, m_obj, load_xy, squeeze=self._squeezed,
                                lever=ctrl.load_use.lever_split)
        self.outcome.lift_check = found.as_dict()
        if not found.passed:
            self.abort(tick, t, f"lift_{found.kind}", found.reason())

    def result(self, injected: list[Fault] | None = None) -> SafetyOutcome:
        """The run's :class:`SafetyOutcome`."""
        if self.guard is not None and math.isfinite(self.guard.margin_min):
            self.outcome.guard_margin_min = self.guard.margin_min
        if self.watch is not None:
            w = self.watch
            self.outcome.zmp_watch_margin_min = w.margin_min if math.isfinite(w.margin_min) else math.nan
            self.outcome.plan_lag_s, self.outcome.slowed_s, self.outcome.paused_s = w.lag, w.slowed_s, w.paused_s
        self.outcome.injected = list(injected or [])
        return self.outcome
