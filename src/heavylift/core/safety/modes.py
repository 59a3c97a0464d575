"""The safety layer's vocabulary: its modes (an IntEnum, as logged in ``safety_mode``), the kinds of event it records,
its settings (the scenario's ``safety`` section) and the outcome of a run."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Any

from heavylift.core.safety.faults import Fault


class SafetyMode(IntEnum):
    """The safety layer's mode, as logged in the ``safety_mode`` channel."""

    NORMAL = 0  #: the plan runs
    ABORTING = 1  #: the way back: lower, release, retreat
    SAFE = 2  #: the safe state: the targets frozen, damping added


NORMAL, ABORTING, SAFE = SafetyMode.NORMAL, SafetyMode.ABORTING, SafetyMode.SAFE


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
    "lift_torque": "can I lift it? the torques the rest of the plan needs with the estimated load exceed a joint's "
                   "limit less the tracking margin: the lift is aborted",
    "lift_grip": "can I lift it? the squeeze the friction needs exceeds what the arms can press: the lift is aborted",
    "lift_pitch": "can I lift it? the estimated load CoM is so far off the palms' line that the pads cannot hold its "
                  "moment: the box turns in the palms or still rests on its support; the lift is aborted",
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
    """The ``safety`` section of a scenario, and the one source of its defaults
    (:data:`heavylift.scenario.schema.SCHEMA` reads them from here).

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
        lift_check: whether "can I lift it?" (:mod:`heavylift.core.safety.lift_check`) runs once the
            first raise has the weight on the F/T sensor(s).
        lift_torque_margin: share of each joint's torque limit it leaves to the controller [-].
        lift_friction: palm-pad friction coefficient it assumes (0: no grip check): a lower bound the
            user knows, as the grip rule's `grasp.friction` (0.5), never the plant's [-].
        lift_torsion_m: the pads' torsional friction length it assumes [m] (0: no pitch check).
        lift_reach_m: before the motion, a palm that eq. 8's static pose leaves farther than this from a
            waypoint of the plan (in x and z) refuses the task [m].
        abort_min_move_s: shortest move of the way back [s].
        abort_pause_s: pause after each move of the way back [s].
        screens: the add-on sensor screens to run, by their names in
            :data:`heavylift.core.safety.screen_registry.SCREENS`.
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
    lift_check: bool = True
    lift_torque_margin: float = 0.05
    lift_friction: float = 0.5
    lift_torsion_m: float = 0.02
    lift_reach_m: float = 0.10
    abort_min_move_s: float = 1.0
    abort_pause_s: float = 0.5
    screens: tuple[str, ...] = ()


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
    #: what "can I lift it?" predicted (LiftPrediction.as_dict()), None if it never ran
    lift_check: dict[str, Any] | None = None
    injected: list[Fault] = field(default_factory=list)
