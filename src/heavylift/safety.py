"""The safety layer between the controller and the actuators: checks, limits, a safe state, aborts.

:class:`SafetyMonitor` sits in the control loop (:mod:`heavylift.loop`) at three points of every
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
retreat; :meth:`heavylift.sequencer.TaskSequencer.abort`). Every event is recorded as a
:class:`FaultRecord` (tick, time, kind, source, cause).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Callable

import numpy as np
from numpy.typing import NDArray

from heavylift.controller import HandTargets, WholeBodyController
from heavylift.faults import FT_CHANNELS, Fault
from heavylift.model import JOINT_NAMES
from heavylift.planning import compensated_reference
from heavylift.sequencer import SIDES, TaskSequencer, minimum_jerk
from heavylift.zmp_watch import ZmpWatch

#: Modes, as logged in the ``safety_mode`` channel.
NORMAL, ABORTING, SAFE = 0, 1, 2
MODE_NAMES: tuple[str, ...] = ("normal", "aborting", "safe")
#: Phase label logged while in the safe state.
SAFE_PHASE = "safe"
#: Sequencer phases in which the palms take an object's weight: an F_z step there may be a load.
LOAD_PHASES = frozenset({"grasp", "lift"})
#: Ticks before an F/T jump over which the palm springs' force trend is taken [-].
LOAD_TREND_TICKS = 20

#: Every kind of event the monitor records, and what it means.
FAULT_KINDS: dict[str, str] = {
    "ft_dropout": "no new F/T sample (the sensor's sample counter stopped) for ft.dropout_ticks ticks",
    "ft_stuck": "every F/T channel repeated its previous value for ft.stuck_ticks samples in a row",
    "ft_nan": "an F/T channel read NaN or infinity",
    "ft_range": "an F/T reading beyond the sensor's range",
    "ft_step": "an F/T channel jumped between two samples and then held its new level (a sudden bias, or a load "
               "that changed at once, e.g. an object falling out of the palms)",
    "encoder_nan": "a joint encoder read NaN or infinity",
    "encoder_range": "a joint encoder read a position outside the joint's range or an implausible velocity",
    "encoder_jump": "a joint position reading jumped faster than the joint can move",
    "joint_position": "a joint went past its range by more than limits.joint_overtravel_rad (pushed through its stop)",
    "joint_velocity": "a joint moved faster than limits.joint_velocity",
    "command_nonfinite": "the controller commanded a non-finite torque",
    "command_range": "the controller commanded a torque beyond the actuator limit",
    "balance": "the balance guard predicted the ZMP leaving the plate: the lift is refused or aborted",
    "slip": "the held mass estimate changed while holding: the object slips in the palms; the lift is aborted",
}


@dataclass(frozen=True)
class FaultRecord:
    """One event the safety monitor reacted to."""

    tick: int
    time: float  # [s]
    kind: str  # a key of FAULT_KINDS
    source: str  # "ft", "encoder:<joint>", "joint:<joint>", "command", "balance", "slip"
    cause: str  # one line, with the numbers

    def as_dict(self) -> dict[str, Any]:
        return {"tick": self.tick, "time_s": self.time, "kind": self.kind, "source": self.source, "cause": self.cause}


@dataclass(frozen=True)
class SafetySettings:
    """The ``safety`` section of a scenario (see :data:`heavylift.config.SCHEMA`).

    Attributes:
        hold_after_fault_s: simulated time the run goes on in the safe state after a fault [s].
        holding_kg: estimated mass above which the palms count as holding an object [kg].
        joint_overtravel: a joint past its range by more than this is a fault [rad]. Leaning on a
            stop is allowed (the 40 kg lift does, with the trunk), pushing through it is not.
        joint_velocity: joint speed limit [rad/s].
        torque_rate: torque rate limit, as a multiple of each joint's torque limit per second [1/s].
        safe_damping: joint damping added in the safe state [N·m·s/rad].
        encoder_tolerance: a position reading this far outside the joint's range is implausible,
            an encoder fault rather than a joint past its stop [rad].
        encoder_rate: a position change per tick above rate·dt, or a velocity reading above it,
            is implausible [rad/s].
        ft_force_range, ft_torque_range: the F/T sensor's range [N], [N·m].
        ft_step_force, ft_step_torque: a change between two samples beyond this starts a step
            candidate [N], [N·m] (an impact, e.g. a joint reaching its stop, gives such jumps too).
        ft_step_flat_force, ft_step_flat_torque: a candidate is a bias if the channel then stays
            within this band for ``ft_step_ticks`` samples [N], [N·m], at a level still more than
            ``ft_step_force``/``ft_step_torque`` from the median of the 20 samples before the jump;
            an impact rings or decays back.
        ft_step_ticks: samples over which a step must hold its level [-].
        ft_step_load_window_s: while grasping or lifting, an F_z step that raises the load is
            watched this long before it counts as a bias: a load arriving through the palms
            shows in the controller's own palm spring forces (eq. 8) too, a sensor bias does not [s].
        ft_step_load_fraction: the share of the F_z step the palm spring forces must follow
            (over their trend before the jump) for the step to be a load [-].
        ft_dropout_ticks: stale ticks in a row that make a dropout [-].
        ft_stuck_ticks: fresh samples in a row, each equal to the last, that make a stuck sensor [-].
        balance: whether the balance guard is on.
        balance_margin: ZMP margin the guard keeps inside the plate while holding [m].
        com_x_min: the farthest back the robot's own CoM gets with its palms forward [m].
        balance_persist_s: the prediction must stay past the limit this long [s].
        zmp_watch: whether the guard also watches the measured (F/T) ZMP during the motion.
        zmp_filter_s: time constant of the low-pass on the measured ZMP [s].
        zmp_slow_margin_m: below this measured margin the task slows down [m] ...
        zmp_pause_margin_m: ... in proportion, down to a pause at this margin [m].
        zmp_abort_margin_m: a measured margin below this is unrecoverable: abort [m].
        pause_max_s: a pause that lasts this long without the margin recovering aborts [s].
        slip: whether the slip detector is on.
        slip_fraction: relative change of the held mass estimate that counts as slip [-].
        slip_settle_s: the estimate must stay within 5 % for this long before it counts as held [s].
        slip_persist_s: the change must last this long (the bump of an impact does not) [s].
        abort_min_move_s: shortest move of the way back [s].
        abort_pause_s: pause after each move of the way back [s].
    """

    hold_after_fault_s: float = 3.0
    holding_kg: float = 2.0
    joint_overtravel: float = 0.05
    joint_velocity: float = 5.0
    torque_rate: float = 40.0
    safe_damping: float = 3.0
    encoder_tolerance: float = 0.3
    encoder_rate: float = 20.0
    ft_force_range: float = 2500.0
    ft_torque_range: float = 400.0
    ft_step_force: float = 40.0
    ft_step_torque: float = 20.0
    ft_step_flat_force: float = 20.0
    ft_step_flat_torque: float = 10.0
    ft_step_ticks: int = 10
    ft_dropout_ticks: int = 5
    ft_stuck_ticks: int = 50
    balance: bool = True
    balance_margin: float = 0.03
    com_x_min: float = -0.12
    balance_persist_s: float = 0.25
    zmp_watch: bool = True
    zmp_filter_s: float = 0.02
    zmp_slow_margin_m: float = 0.025
    zmp_pause_margin_m: float = 0.015
    zmp_abort_margin_m: float = 0.0
    pause_max_s: float = 3.0
    ft_step_load_window_s: float = 0.3
    ft_step_load_fraction: float = 0.5
    slip: bool = True
    slip_fraction: float = 0.15
    slip_settle_s: float = 0.5
    slip_persist_s: float = 0.25
    abort_min_move_s: float = 1.0
    abort_pause_s: float = 0.5

    @classmethod
    def from_config(cls, section: dict[str, Any]) -> SafetySettings:
        """Read a validated ``safety`` section."""
        lim, enc, ft, bal, slip, abort = (section[k] for k in ("limits", "encoder", "ft", "balance", "slip", "abort"))
        return cls(
            hold_after_fault_s=section["hold_after_fault_s"], holding_kg=section["holding_kg"],
            joint_overtravel=lim["joint_overtravel_rad"], joint_velocity=lim["joint_velocity"],
            torque_rate=lim["torque_rate"], safe_damping=lim["safe_damping"],
            encoder_tolerance=enc["range_tolerance_rad"], encoder_rate=enc["rate_max"],
            ft_force_range=ft["force_range_n"], ft_torque_range=ft["torque_range_nm"],
            ft_step_force=ft["step_force_n"], ft_step_torque=ft["step_torque_nm"],
            ft_step_flat_force=ft["step_flat_force_n"], ft_step_flat_torque=ft["step_flat_torque_nm"],
            ft_step_ticks=ft["step_ticks"],
            ft_dropout_ticks=ft["dropout_ticks"], ft_stuck_ticks=ft["stuck_ticks"],
            balance=bal["enabled"], balance_margin=bal["min_margin_m"], com_x_min=bal["com_x_min"],
            balance_persist_s=bal["persist_s"], zmp_watch=bal["zmp_watch"], zmp_filter_s=bal["zmp_filter_s"],
            zmp_slow_margin_m=bal["zmp_slow_margin_m"], zmp_pause_margin_m=bal["zmp_pause_margin_m"],
            zmp_abort_margin_m=bal["zmp_abort_margin_m"], pause_max_s=bal["pause_max_s"],
            ft_step_load_window_s=ft["step_load_window_s"], ft_step_load_fraction=ft["step_load_fraction"],
            slip=slip["enabled"], slip_fraction=slip["change_fraction"], slip_settle_s=slip["settle_s"],
            slip_persist_s=slip["persist_s"],
            abort_min_move_s=abort["min_move_s"], abort_pause_s=abort["pause_s"],
        )


@dataclass
class SafetyOutcome:
    """What the safety layer did in a run (for the summary)."""

    faults: list[FaultRecord] = field(default_factory=list)
    reason: str | None = None
    aborted: bool = False
    rate_limited_ticks: int = 0
    guard_margin_min: float = math.nan  # [m]
    #: least measured (F/T, low-passed) ZMP margin the watch saw [m]
    zmp_watch_margin_min: float = math.nan
    #: plan time lost to slowing down and pausing [s]; wall time spent slowed / paused [s]
    plan_lag_s: float = 0.0
    slowed_s: float = 0.0
    paused_s: float = 0.0
    #: F_z steps taken for a load arriving through the palms (not faults)
    load_steps: int = 0
    injected: list[Fault] = field(default_factory=list)


class BalanceGuard:
    """Predicts the static ZMP of the rest of the plan from the estimated mass and the planner.

    The robot's CoM settles at the planner's mass-compensated reference x_ref (eqs. 1 and 4),
    but no further back than ``com_x_min``; with the object at x_obj the total CoM, the static
    ZMP, is then (m_rob·max(x_ref, com_x_min) + m̃·x_obj)/(m_rob + m̃) (eq. 3). It grows with
    x_obj, so its worst case over the rest of the plan is at the largest palm-midpoint x still
    ahead. Without a CoM task (planner ``none``) the guard can only take the CoM as it is.

    The plan is infeasible when that ZMP leaves the plate; while an object is held
    (m̃ >= ``holding_kg``) it must also keep ``margin`` inside, since the transients of the lift
    come on top of it. Empty-handed the planner's own target is what counts: BPB puts it up to
    the plate edge (u_x) by design, and a planner made for a larger plate is refused.

    Args:
        controller: the eq. 8 controller (its planner, model mass and compensation setting).
        sequencer: the plan, sampled once here for the palm-midpoint x ahead of every time.
        radius: plate radius [m].
        margin: ZMP margin kept while holding [m].
        com_x_min: the farthest back the robot's own CoM gets [m].
        holding_kg: estimated mass from which an object counts as held [kg].
        persist_ticks: ticks in a row the prediction must be past the limit (the estimate's
            bump when a joint reaches its stop must not abort a feasible lift) [-].
        sample_s: period at which the plan is sampled [s].
    """

    def __init__(self, controller: WholeBodyController, sequencer: TaskSequencer, radius: float, margin: float,
                 com_x_min: float, holding_kg: float, persist_ticks: int = 1, sample_s: float = 0.05) -> None:
        self.controller = controller
        self.persist_ticks = max(1, persist_ticks)
        self._over = 0
        self.radius = radius
        self.margin = margin
        self.com_x_min = com_x_min
        self.holding_kg = holding_kg
        times = np.arange(0.0, sequencer.duration + sample_s, sample_s)
        xs = np.array([0.5 * (p["left"][0] + p["right"][0]) for p in (sequencer.sample(t)[1] for t in times)])
        self._times = times
        self._ahead = np.maximum.accumulate(xs[::-1])[::-1]  # largest x from each sample on
        self.margin_min = math.inf

    def x_ahead(self, t: float) -> float:
        """Largest palm-midpoint x of the plan from time ``t`` [s] on [m]."""
        i = int(np.searchsorted(self._times, t, side="left"))
        i = max(0, i - 1)  # the sample at or before t covers the move in progress
        return float(self._ahead[i])

    def predicted_zmp(self, x_obj: float, m_obj: float, com_x: float) -> float:
        """Static ZMP x with ``m_obj`` [kg] held at ``x_obj`` [m] (robot CoM now at ``com_x``) [m]."""
        ctrl = self.controller
        m_rob = ctrl.robot.mass
        if ctrl.planner is None:
            x_rob = com_x
        else:
            x_t = float(ctrl.planner.x_target(x_obj))
            x_ref = compensated_reference(x_t, x_obj, m_obj, m_rob) if ctrl.mass_compensation else x_t
            x_rob = max(float(x_ref), self.com_x_min)
        return (m_rob * x_rob + m_obj * x_obj) / (m_rob + m_obj)

    def check(self, t: float, m_obj: float, x_obj: float, com_x: float) -> str | None:
        """None if the rest of the plan balances, else why not (one line)."""
        x = max(x_obj, self.x_ahead(t))
        zmp = self.predicted_zmp(x, m_obj, com_x)
        holding = m_obj >= self.holding_kg
        limit = self.radius - (self.margin if holding else 0.0)
        self.margin_min = min(self.margin_min, self.radius - zmp)
        if zmp <= limit:
            self._over = 0
            return None
        self._over += 1
        if self._over < self.persist_ticks:
            return None
        if holding:
            return (f"balance guard: holding {m_obj:.1f} kg (estimated) at x_obj {x:.2f} m the ZMP would reach "
                    f"x {zmp:.3f} m, past {limit:.3f} m (plate radius {self.radius} m less the {self.margin} m "
                    "margin): lift aborted, object set back down")
        if self.controller.planner is None:
            return (f"balance guard: with no CoM task the robot's CoM is at x {zmp:.3f} m, outside the "
                    f"{self.radius} m plate: task refused")
        return (f"balance guard: the plan takes the palms to x_obj {x:.2f} m, where the CoM would be at x {zmp:.3f} m, "
                f"outside the {self.radius} m plate: task refused")


class SlipDetector:
    """Slip of the held object, from the base F/T mass estimate alone.

    A rigid object held firmly weighs the same all along: once the estimate has settled
    (within 5 % over ``settle_s``, above ``holding_kg``) it is the held mass, and a later change
    by more than ``fraction`` of it, lasting ``persist_s``, means the grasp changed. Down: the
    object slides out of the palms or rests on something. Up: the palms had been sliding along
    it and only now catch its full weight. (A joint reaching its stop bumps the estimate for a
    tenth of a second: the 40 kg lift's trunk does; ``persist_s`` lets that pass.) The robot has
    no tactile sensing, and the object's pose is not known to the controller, so this is what it
    can see.

    Args:
        holding_kg: estimated mass from which an object counts as held [kg].
        fraction: relative change that is slip [-].
        settle_s: time the estimate must stay within 5 % to count as held [s].
        persist_s: time the change must last [s].
        dt: control period [s].
        every: ticks between the samples of the settling window [-].
    """

    def __init__(self, holding_kg: float, fraction: float, settle_s: float, persist_s: float, dt: float,
                 every: int = 10) -> None:
        self.holding_kg = holding_kg
        self.fraction = fraction
        self._persist_ticks = max(1, int(round(persist_s / dt)))
        self._off_since: int | None = None
        self._every = every
        self._window = np.full(max(2, int(round(settle_s / (dt * every)))), np.nan)
        self._n = 0
        self.held: float | None = None

    def update(self, tick: int, m_obj: float) -> str | None:
        """Feed the tick's estimate [kg]; None, or the slip's description (one line)."""
        if self.held is not None:
            if abs(m_obj - self.held) <= self.fraction * self.held:
                self._off_since = None
                return None
            if self._off_since is None:
                self._off_since = tick
            if tick - self._off_since + 1 < self._persist_ticks:
                return None
            return (f"slip: the held mass estimate moved from {self.held:.1f} kg to {m_obj:.1f} kg "
                    f"(more than {self.fraction:.0%} for {self._persist_ticks} ticks) while holding: "
                    "the object slips in the palms; lift aborted")
        if tick % self._every:
            return None
        self._window[self._n % len(self._window)] = m_obj
        self._n += 1
        if self._n >= len(self._window):
            lo, hi, mean = float(self._window.min()), float(self._window.max()), float(self._window.mean())
            if mean >= self.holding_kg and hi - lo <= 0.05 * mean:
                self.held = mean
        return None


class SafetyMonitor:
    """The safety layer of one run; plugs into :class:`heavylift.loop.ControlLoop` as its supervisor.

    Args:
        settings: thresholds and switches.
        controller: the eq. 8 controller (its model, estimator and planner).
        sequencer: the plan; aborted through :meth:`~heavylift.sequencer.TaskSequencer.abort`.
        epsilon: ε of eq. 8 against plan time (the loop's schedule), retraced on an abort.
        radius: plate radius [m] for the balance guard.
        watch_from_s: the balance guard and the slip detector start at this time [s] (the end of
            the F/T tare: before it the mass estimate means nothing).
    """

    def __init__(self, settings: SafetySettings, controller: WholeBodyController, sequencer: TaskSequencer,
                 epsilon: Callable[[float], float], radius: float, watch_from_s: float = 0.0,
                 sensor_height: float = 0.0) -> None:
        self.settings = settings
        self.watch_from_s = watch_from_s
        self.controller = controller
        self.sequencer = sequencer
        self._epsilon = epsilon
        robot = controller.robot
        self._dt = controller.dt
        self._lo, self._hi = robot.joint_range[:, 0].copy(), robot.joint_range[:, 1].copy()
        self._limit = robot.torque_limit.copy()
        self._rate_step = settings.torque_rate * self._limit * self._dt
        self.guard = (BalanceGuard(controller, sequencer, radius, settings.balance_margin, settings.com_x_min,
                                   settings.holding_kg, int(round(settings.balance_persist_s / self._dt)))
                      if settings.balance else None)
        #: the measured-ZMP watch and the plan clock (heavylift.zmp_watch)
        self.watch = (ZmpWatch(radius, sensor_height, self._dt, settings.zmp_filter_s, settings.zmp_slow_margin_m,
                               settings.zmp_pause_margin_m, settings.zmp_abort_margin_m, settings.pause_max_s)
                      if settings.balance and settings.zmp_watch else None)
        self._tp = 0.0  # plan time of the tick [s]
        self._phase = ""
        self.slip = (SlipDetector(settings.holding_kg, settings.slip_fraction, settings.slip_settle_s,
                                  settings.slip_persist_s, self._dt) if settings.slip else None)
        self.mode = NORMAL
        self.outcome = SafetyOutcome()
        self._recorded: set[tuple[str, str]] = set()
        # encoders
        n = len(self._lo)
        self._enc_failed = np.zeros(n, dtype=bool)
        self._enc_failed_any = False
        self._q_good = np.zeros(n)
        self._q_prev: NDArray[np.float64] | None = None
        self._zeros = np.zeros(n)
        # F/T
        self._ft_failed = False
        self._ft_seq: Any = None
        self._stale = 0
        self._same = 0
        self._ft_prev: NDArray[np.float64] | None = None
        self._ft_good = np.zeros(6)
        self._gap_hold = False
        self._ft_hist = np.zeros((20, 6))  # the last fresh samples, for the level before a jump
        self._ft_count = 0
        self._step_base: NDArray[np.float64] | None = None  # level before a step candidate
        self._step_post: list[NDArray[np.float64]] = []  # samples since its jump
        self._step_channels = np.zeros(6, dtype=bool)
        self._step_jump = np.array((settings.ft_step_force,) * 3 + (settings.ft_step_torque,) * 3)
        self._step_flat = np.array((settings.ft_step_flat_force,) * 3 + (settings.ft_step_flat_torque,) * 3)
        self._load_ticks = int(round(settings.ft_step_load_window_s / self._dt))
        self._estimates = np.zeros(max(settings.ft_stuck_ticks, settings.ft_step_ticks + self._load_ticks) + 2)
        self._springs = np.zeros(len(self._estimates))  # the controller's palm spring F_z, per tick [N]
        self._load_check: tuple[int, float, float, float, str, float] | None = None
        # safe state and abort
        self._safe_since = math.inf
        self._held: dict[str, NDArray[np.float64]] | None = None
        self._held_eps = 0.0
        self._still = {side: np.zeros(3) for side in SIDES}
        self._eps = 0.0
        self._eps_abort = 0.0
        self._moves: list[tuple[float, float, float, float]] = []
        self._tau_prev: NDArray[np.float64] | None = None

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
        and pausing cost (:class:`heavylift.zmp_watch.ZmpWatch`); ``t`` itself if never slowed."""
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

    # -- 1. sensors in --------------------------------------------------------------------------

    def screen(self, tick: int, t: float, robot: Any, q: NDArray[np.float64], qdot: NDArray[np.float64],
               wrench: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Check the tick's readings; returns the ones the controller may use."""
        q_use, qdot_use = self._screen_encoders(tick, t, q, qdot)
        wrench_use = self._screen_ft(tick, t, getattr(robot, "wrench_sequence", None), wrench)
        if self.watch is not None and not self._ft_failed:
            self.watch.measure(wrench_use)
        return q_use, qdot_use, wrench_use

    def _screen_encoders(self, tick: int, t: float, q: NDArray[np.float64],
                         qdot: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        s = self.settings
        if self._q_prev is not None and self._fast_encoders_ok(q, qdot):
            # the common tick: every reading plausible and no joint failed before; the same
            # outcome as the full screen below, in a handful of vector operations
            self._q_prev[:] = q
            self._q_good[:] = q
            return q, qdot
        finite = np.isfinite(q) & np.isfinite(qdot)
        qz = np.where(finite, q, 0.0)
        qdz = np.where(finite, qdot, 0.0)
        outside = ((qz < self._lo - s.encoder_tolerance) | (qz > self._hi + s.encoder_tolerance)
                   | (np.abs(qdz) > s.encoder_rate))
        change = np.zeros(len(qz))
        if self._q_prev is not None:
            prev_ok = np.isfinite(self._q_prev)
            change = np.where(prev_ok, qz - np.where(prev_ok, self._q_prev, 0.0), 0.0)
        jump = np.abs(change) > s.encoder_rate * self._dt
        self._q_prev = np.array(q, dtype=float)
        bad = (~finite | outside | jump) & ~self._enc_failed
        for j in np.flatnonzero(bad):
            name = JOINT_NAMES[j]
            if not finite[j]:
                self.fault(tick, t, "encoder_nan", f"encoder:{name}", f"{name} read q = {q[j]}, qdot = {qdot[j]}")
            elif outside[j]:
                self.fault(tick, t, "encoder_range", f"encoder:{name}",
                           f"{name} read q = {q[j]:.4f} rad, qdot = {qdot[j]:.3f} rad/s; range "
                           f"{self._lo[j]:.3f} … {self._hi[j]:.3f} rad, |qdot| <= {s.encoder_rate} rad/s")
            else:
                self.fault(tick, t, "encoder_jump", f"encoder:{name}",
                           f"{name} jumped {change[j]:+.4f} rad in one tick (faster than {s.encoder_rate} rad/s)")
        self._enc_failed |= bad
        self._enc_failed_any = bool(self._enc_failed.any())
        good = ~self._enc_failed
        self._q_good[good] = q[good]
        if self.mode != SAFE:
            self._check_motion(tick, t, qz, qdz, good)
        if not self._enc_failed.any():
            return q, qdot
        return np.where(self._enc_failed, self._q_good, q), np.where(self._enc_failed, self._zeros, qdot)

    def _fast_encoders_ok(self, q: NDArray[np.float64], qdot: NDArray[np.float64]) -> bool:
        """True when the full encoder screen would find nothing (a NaN makes every test fail)."""
        s = self.settings
        if self._enc_failed_any or self._q_prev is None:
            return False
        # joint_overtravel is the tighter of the two range tests, the speed limit the tighter of two
        past = max(float((self._lo - q).max()), float((q - self._hi).max()))
        speed = float(np.abs(qdot).max())
        jump = float(np.abs(q - self._q_prev).max())
        return (past <= min(s.joint_overtravel, s.encoder_tolerance)
                and speed <= min(s.joint_velocity, s.encoder_rate)
                and jump <= s.encoder_rate * self._dt)

    def _check_motion(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
                      good: NDArray[np.bool_]) -> None:
        s = self.settings
        near = good & ((q < self._lo - s.joint_overtravel) | (q > self._hi + s.joint_overtravel))
        fast = good & (np.abs(qdot) > s.joint_velocity)
        for j in np.flatnonzero(near):
            name = JOINT_NAMES[j]
            self.fault(tick, t, "joint_position", f"joint:{name}",
                       f"{name} at {q[j]:.4f} rad, more than {s.joint_overtravel} rad past its range "
                       f"{self._lo[j]:.3f} … {self._hi[j]:.3f} rad")
        for j in np.flatnonzero(fast):
            name = JOINT_NAMES[j]
            self.fault(tick, t, "joint_velocity", f"joint:{name}",
                       f"{name} moving at {qdot[j]:+.3f} rad/s, over the {s.joint_velocity} rad/s limit")

    def _screen_ft(self, tick: int, t: float, sequence: Any, wrench: NDArray[np.float64]) -> NDArray[np.float64]:
        s = self.settings
        fresh = sequence is None or sequence != self._ft_seq
        self._ft_seq = sequence
        if self._ft_failed:
            return self._ft_good
        estimator = self.controller.estimator
        if not fresh:
            self._stale += 1
            if not estimator.frozen:  # hold the estimate over a gap rather than feed it a repeat
                estimator.freeze()
                self._gap_hold = True
            if self._stale >= s.ft_dropout_ticks:
                self._ft_fault(tick, t, "ft_dropout", f"no new F/T sample for {self._stale} ticks "
                               f"({self._stale * self._dt * 1e3:.0f} ms)")
            return self._ft_good
        self._stale = 0
        if self._load_check is not None and self._follow_load(tick, t):
            return self._ft_good
        finite = np.isfinite(wrench)
        if not finite.all():
            names = ", ".join(FT_CHANNELS[i] for i in np.flatnonzero(~finite))
            self._ft_fault(tick, t, "ft_nan", f"F/T channel(s) {names} read {wrench[~finite][0]}")
            return self._ft_good
        force, torque = np.abs(wrench[:3]).max(), np.abs(wrench[3:]).max()
        if force > s.ft_force_range or torque > s.ft_torque_range:
            self._ft_fault(tick, t, "ft_range", f"F/T read |F| {force:.0f} N, |M| {torque:.0f} N·m; range "
                           f"{s.ft_force_range:.0f} N, {s.ft_torque_range:.0f} N·m")
            return self._ft_good
        prev = self._ft_prev
        if prev is not None:
            if self._step_confirmed(wrench, prev):
                base, post, channels = self._step_base, np.array(self._step_post), self._step_channels
                assert base is not None  # a step is confirmed only while it has a candidate's base
                i = int(np.flatnonzero(channels)[0])
                unit = "N" if i < 3 else "N·m"
                size = float(post[:, i].mean() - base[i])
                # the estimator took the samples since the jump; go back to the estimate before it
                before = self._estimates[(tick - len(post)) % len(self._estimates)] if tick >= len(post) else 0.0
                cause = (f"F/T {FT_CHANNELS[i]} jumped by {size:+.1f} {unit} and held it for {len(post)} samples "
                         f"(a jump over {self._step_jump[i]:g} {unit} that stays within {self._step_flat[i]:g} {unit})")
                fz_step = float(post[:, 2].mean() - base[2])
                if (self._load_ticks > 0 and self._load_check is None and self._phase in LOAD_PHASES
                        and channels[2] and tick >= len(post) + LOAD_TREND_TICKS):
                    # the load changed while grasping or lifting: through the palms, or a sensor bias?
                    self._start_load_check(tick - len(post) + 1, fz_step, cause)
                    self._step_base = None
                else:
                    self._ft_fault(tick, t, "ft_step", cause + ": a sudden bias, or a load that changed at once",
                                   frozen_at=before)
                    return self._ft_good
            self._same = self._same + 1 if np.array_equal(wrench, prev) else 0
            if self._same >= s.ft_stuck_ticks:
                # the estimator already took the repeats; go back to the estimate before them
                before = self._estimates[(tick - self._same) % len(self._estimates)] if tick >= self._same else 0.0
                self._ft_fault(tick, t, "ft_stuck", f"every F/T channel repeated itself for {self._same} samples "
                               f"({self._same * self._dt * 1e3:.0f} ms)", frozen_at=before)
                return self._ft_good
        self._ft_prev = np.array(wrench, dtype=float)
        self._ft_good[:] = wrench
        if self._gap_hold and self.mode != SAFE:
            estimator.unfreeze()
            self._gap_hold = False
        return wrench

    def _step_confirmed(self, wrench: NDArray[np.float64], prev: NDArray[np.float64]) -> bool:
        """Follow step candidates: a jump, then ``ft_step_ticks`` samples that hold the new level."""
        if self._step_base is not None:
            self._step_post.append(np.array(wrench, dtype=float))
            post = np.array(self._step_post)
            spread = post.max(axis=0) - post.min(axis=0)
            if (spread[self._step_channels] > self._step_flat[self._step_channels]).any():
                self._step_base = None  # it rang or decayed: an impact, not a bias
            elif len(self._step_post) >= self.settings.ft_step_ticks:
                moved = np.abs(post.mean(axis=0) - self._step_base) > self._step_jump
                if (moved & self._step_channels).any():
                    return True
                self._step_base = None  # it settled back: a spike
        jumped = np.abs(wrench - prev) > self._step_jump
        if self._step_base is None and jumped.any():
            filled = self._ft_hist[: min(self._ft_count, len(self._ft_hist))]
            self._step_base = np.median(filled, axis=0) if len(filled) else np.array(prev, dtype=float)
            self._step_post = [np.array(wrench, dtype=float)]
            self._step_channels = jumped
        if self._step_base is None:
            self._ft_hist[self._ft_count % len(self._ft_hist)] = wrench
            self._ft_count += 1
        return False

    def _start_load_check(self, jump_tick: int, fz_step: float, cause: str) -> None:
        """Watch the palm spring forces after an F_z step of ``fz_step`` [N] (either sign) that began at
        ``jump_tick``."""
        n = len(self._springs)
        ref = float(self._springs[(jump_tick - 1) % n])
        slope = (ref - float(self._springs[(jump_tick - 1 - LOAD_TREND_TICKS) % n])) / LOAD_TREND_TICKS
        self._load_check = (jump_tick, ref, slope, fz_step, cause, 0.0)

    def _follow_load(self, tick: int, t: float) -> bool:
        """One tick of a load check; True if it ended in an ``ft_step`` fault.

        A load that arrives through the palms (the object settling into them, breaking free of its
        support) loads the palms' springs of eq. 8 as they give way under it: their vertical force,
        which the controller computes from its own targets and encoders, rises with the F/T step
        within a few tens of ms. A sensor bias moves the F/T reading alone. The springs' force is
        compared with its trend over the 20 ticks before the jump, so the steady take-over of the
        weight during a lift does not count.
        """
        assert self._load_check is not None
        jump_tick, ref, slope, size, cause, best = self._load_check
        elapsed = tick - jump_tick
        # in the step's direction: a load arriving raises both, one leaving lowers both
        followed = math.copysign(1.0, size) * (self.controller.palm_spring_z - (ref + slope * elapsed))
        best = max(best, followed)
        if followed >= self.settings.ft_step_load_fraction * abs(size):
            self._load_check = None
            self.outcome.load_steps += 1
            return False
        if elapsed < self.settings.ft_step_ticks + self._load_ticks:
            self._load_check = (jump_tick, ref, slope, size, cause, best)
            return False
        self._load_check = None
        before = self._estimates[(jump_tick - 1) % len(self._estimates)] if jump_tick >= 1 else 0.0
        self._ft_fault(tick, t, "ft_step", cause + f", while the palm spring forces (eq. 8) followed at most "
                       f"{best:.1f} N of it in {elapsed * self._dt * 1e3:.0f} ms: a sensor bias, not a load",
                       frozen_at=before)
        return True

    def _ft_fault(self, tick: int, t: float, kind: str, cause: str, frozen_at: float | None = None) -> None:
        self._ft_failed = True
        estimator = self.controller.estimator
        estimator.freeze(max(0.0, float(frozen_at)) if frozen_at is not None else None)
        self.controller.mass_estimate = estimator.estimate
        self.fault(tick, t, kind, "ft", cause)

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
        plain = bool((np.abs(out) <= self._limit * (1.0 + 1e-9)).all())
        finite = np.isfinite(out) if not plain else None
        if finite is not None and not finite.all():
            j = int(np.flatnonzero(~finite)[0])
            self.fault(tick, t, "command_nonfinite", "command", f"{JOINT_NAMES[j]} commanded {out[j]} N·m")
            gravity = self.controller.robot.gravity
            out[~finite] = np.where(np.isfinite(gravity), gravity, 0.0)[~finite]
        over = np.abs(out) > self._limit * (1.0 + 1e-9) if not plain else None
        if over is not None and over.any():
            j = int(np.flatnonzero(over)[0])
            self.fault(tick, t, "command_range", "command",
                       f"{JOINT_NAMES[j]} commanded {out[j]:.1f} N·m, beyond its {self._limit[j]:.0f} N·m limit")
        if self.mode == SAFE and s.safe_damping > 0:
            out -= s.safe_damping * qdot
        if self._enc_failed_any and self._tau_prev is not None:
            # feedback on a reading that no longer moves means nothing: keep the joint's last torque
            out[self._enc_failed] = self._tau_prev[self._enc_failed]
        if not plain or self.mode == SAFE:
            np.clip(out, -self._limit, self._limit, out=out)
        if self._tau_prev is not None:
            delta = out - self._tau_prev
            if (np.abs(delta) > self._rate_step).any():
                out = self._tau_prev + np.clip(delta, -self._rate_step, self._rate_step)
                self.outcome.rate_limited_ticks += 1
        self._tau_prev = out
        m_obj = self.controller.mass_estimate
        self._estimates[tick % len(self._estimates)] = m_obj
        self._springs[tick % len(self._springs)] = self.controller.palm_spring_z
        if self.mode == NORMAL and t >= self.watch_from_s:
            self._watch(tick, t, m_obj)
        return out

    def _watch(self, tick: int, t: float, m_obj: float) -> None:
        ctrl = self.controller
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


def build_safety_monitor(config: dict[str, Any], controller: WholeBodyController, sequencer: TaskSequencer,
                         epsilon: Callable[[float], float]) -> SafetyMonitor | None:
    """The safety monitor of a resolved scenario config (None when ``safety.enabled`` is false)."""
    section = config["safety"]
    if not section["enabled"]:
        return None
    return SafetyMonitor(SafetySettings.from_config(section), controller, sequencer, epsilon,
                         radius=config["plate"]["radius"], watch_from_s=config["estimator"]["tare_s"],
                         sensor_height=config["plate"]["thickness"])
