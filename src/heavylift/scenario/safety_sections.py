"""The safety section of the scenario schema (``safety.*``): the layer between controller and actuators
(:mod:`heavylift.core.safety`), one frozen dataclass per subsection, whose defaults and units are
:class:`SafetySettings`' own; :attr:`SafetySection.settings` gives the monitor its settings."""

from __future__ import annotations

from dataclasses import dataclass, field

from heavylift.core.safety.modes import SafetySettings
from heavylift.core.safety.screen_registry import SCREENS
from heavylift.scenario.fields import Field, between, leaf, non_negative, number, positive, up_to

_SAFETY = SafetySettings()


# the safety layer between controller and actuators (heavylift.core.safety): defaults and units in SafetySettings
@dataclass(frozen=True)
class SafetyLimits:
    joint_overtravel_rad: float = leaf(non_negative(_SAFETY.joint_overtravel))
    joint_velocity: float = leaf(positive(_SAFETY.joint_velocity))
    torque_rate: float = leaf(positive(_SAFETY.torque_rate))
    safe_damping: float = leaf(non_negative(_SAFETY.safe_damping))


@dataclass(frozen=True)
class SafetyEncoder:
    range_tolerance_rad: float = leaf(non_negative(_SAFETY.encoder_tolerance))
    rate_max: float = leaf(positive(_SAFETY.encoder_rate))


@dataclass(frozen=True)
class SafetyFt:
    force_range_n: float = leaf(positive(_SAFETY.ft_force_range))
    torque_range_nm: float = leaf(positive(_SAFETY.ft_torque_range))
    step_force_n: float = leaf(positive(_SAFETY.ft_step_force))
    step_torque_nm: float = leaf(positive(_SAFETY.ft_step_torque))
    step_flat_force_n: float = leaf(positive(_SAFETY.ft_step_flat_force))
    step_flat_torque_nm: float = leaf(positive(_SAFETY.ft_step_flat_torque))
    step_ticks: int = leaf(Field(_SAFETY.ft_step_ticks, int, lambda v: v >= 2, ">= 2"))
    dropout_ticks: int = leaf(Field(_SAFETY.ft_dropout_ticks, int, lambda v: v >= 1, ">= 1"))
    stuck_ticks: int = leaf(Field(_SAFETY.ft_stuck_ticks, int, lambda v: v >= 2, ">= 2"))
    # a step while grasping or lifting that the palm spring forces follow is a load, not a bias
    step_load_window_s: float = leaf(up_to(_SAFETY.ft_step_load_window_s, 10.0, " s"))
    step_load_fraction: float = leaf(number(_SAFETY.ft_step_load_fraction, lambda v: 0 < v <= 1, "in (0, 1]"))


@dataclass(frozen=True)
class SafetyBalance:
    enabled: bool = leaf(Field(_SAFETY.balance, bool))
    min_margin_m: float = leaf(non_negative(_SAFETY.balance_margin))
    com_x_min: float = leaf(number(_SAFETY.com_x_min))
    persist_s: float = leaf(positive(_SAFETY.balance_persist_s))
    # the measured (F/T) ZMP watched during the motion: slow, pause, resume, abort
    zmp_watch: bool = leaf(Field(_SAFETY.zmp_watch, bool))
    zmp_filter_s: float = leaf(up_to(_SAFETY.zmp_filter_s, 5.0, " s"))
    zmp_slow_margin_m: float = leaf(between(_SAFETY.zmp_slow_margin_m, 0.0, 1.0, " m"))
    zmp_pause_margin_m: float = leaf(between(_SAFETY.zmp_pause_margin_m, 0.0, 1.0, " m"))
    zmp_abort_margin_m: float = leaf(between(_SAFETY.zmp_abort_margin_m, -1.0, 1.0, " m"))
    pause_max_s: float = leaf(up_to(_SAFETY.pause_max_s, 600.0, " s"))


@dataclass(frozen=True)
class SafetySlip:
    enabled: bool = leaf(Field(_SAFETY.slip, bool))
    change_fraction: float = leaf(number(_SAFETY.slip_fraction, lambda v: 0 < v < 1, "in (0, 1)"))
    settle_s: float = leaf(positive(_SAFETY.slip_settle_s))
    persist_s: float = leaf(positive(_SAFETY.slip_persist_s))


@dataclass(frozen=True)
class SafetyLiftCheck:
    # "can I lift it?": torques and grip the rest of the plan needs with the estimated load
    enabled: bool = leaf(Field(_SAFETY.lift_check, bool))
    torque_margin: float = leaf(number(_SAFETY.lift_torque_margin, lambda v: 0 <= v < 1, "in [0, 1)"))
    friction: float = leaf(between(_SAFETY.lift_friction, 0.0, 10.0, ""))
    torsion_m: float = leaf(between(_SAFETY.lift_torsion_m, 0.0, 1.0, " m"))
    reach_tolerance_m: float = leaf(between(_SAFETY.lift_reach_m, 0.0, 10.0, " m"))


@dataclass(frozen=True)
class SafetyAbort:
    min_move_s: float = leaf(positive(_SAFETY.abort_min_move_s))
    pause_s: float = leaf(non_negative(_SAFETY.abort_pause_s))


@dataclass(frozen=True)
class SafetySection:
    enabled: bool = leaf(Field(True, bool))
    hold_after_fault_s: float = leaf(up_to(_SAFETY.hold_after_fault_s, 600.0, " s"))
    holding_kg: float = leaf(positive(_SAFETY.holding_kg))
    limits: SafetyLimits = field(default_factory=SafetyLimits)
    encoder: SafetyEncoder = field(default_factory=SafetyEncoder)
    ft: SafetyFt = field(default_factory=SafetyFt)
    balance: SafetyBalance = field(default_factory=SafetyBalance)
    slip: SafetySlip = field(default_factory=SafetySlip)
    lift_check: SafetyLiftCheck = field(default_factory=SafetyLiftCheck)
    abort: SafetyAbort = field(default_factory=SafetyAbort)
    # add-on sensor screens by name (heavylift.core.safety.screen_registry.SCREENS), after the built-ins
    screens: tuple[str, ...] = leaf(Field([], list, lambda v: all(isinstance(x, str) and x in SCREENS for x in v),
                                          "a list of registered screen names (heavylift.core.safety.screen_registry)"))

    @property
    def settings(self) -> SafetySettings:
        """The monitor's :class:`SafetySettings` (its names and units)."""
        lim, enc, ft, bal, slip, abort = self.limits, self.encoder, self.ft, self.balance, self.slip, self.abort
        return SafetySettings(
            hold_after_fault_s=self.hold_after_fault_s, holding_kg=self.holding_kg,
            joint_overtravel=lim.joint_overtravel_rad, joint_velocity=lim.joint_velocity,
            torque_rate=lim.torque_rate, safe_damping=lim.safe_damping,
            encoder_tolerance=enc.range_tolerance_rad, encoder_rate=enc.rate_max,
            ft_force_range=ft.force_range_n, ft_torque_range=ft.torque_range_nm,
            ft_step_force=ft.step_force_n, ft_step_torque=ft.step_torque_nm,
            ft_step_flat_force=ft.step_flat_force_n, ft_step_flat_torque=ft.step_flat_torque_nm,
            ft_step_ticks=ft.step_ticks, ft_dropout_ticks=ft.dropout_ticks, ft_stuck_ticks=ft.stuck_ticks,
            balance=bal.enabled, balance_margin=bal.min_margin_m, com_x_min=bal.com_x_min,
            balance_persist_s=bal.persist_s, zmp_watch=bal.zmp_watch, zmp_filter_s=bal.zmp_filter_s,
            zmp_slow_margin_m=bal.zmp_slow_margin_m, zmp_pause_margin_m=bal.zmp_pause_margin_m,
            zmp_abort_margin_m=bal.zmp_abort_margin_m, pause_max_s=bal.pause_max_s,
            ft_step_load_window_s=ft.step_load_window_s, ft_step_load_fraction=ft.step_load_fraction,
            slip=slip.enabled, slip_fraction=slip.change_fraction, slip_settle_s=slip.settle_s,
            slip_persist_s=slip.persist_s, lift_check=self.lift_check.enabled,
            lift_torque_margin=self.lift_check.torque_margin, lift_friction=self.lift_check.friction,
            lift_torsion_m=self.lift_check.torsion_m, lift_reach_m=self.lift_check.reach_tolerance_m,
            abort_min_move_s=abort.min_move_s, abort_pause_s=abort.pause_s, screens=tuple(self.screens),
        )
