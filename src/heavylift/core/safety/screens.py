"""Sensors in: the safety monitor's screen of the encoders and the base F/T sensor, before the
controller uses them (:meth:`SensorScreens.screen`).

Non-finite or implausible encoder readings (out of the joint's range, a jump faster than any joint
moves); joint position and velocity limits; the F/T sensor's dropout (its sample counter stops),
stuck value, NaN, out-of-range values and sudden steps (a bias, told apart from a load arriving
through the palms). A bad F/T sample never reaches the mass estimator.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import Controller
from heavylift.core.safety.faults import FT_CHANNELS
from heavylift.core.safety.modes import (
    LOAD_PHASES,
    LOAD_TREND_TICKS,
    SAFE,
    SafetyMode,
    SafetyOutcome,
    SafetySettings,
)
from heavylift.core.safety.reaction import ReactionModel
from heavylift.core.safety.screen_registry import SCREENS
from heavylift.core.safety.zmp_watch import ZmpWatch

# ufunc reductions called directly: ndarray.max/.all/.any go through a Python wrapper
# (numpy._core._methods) that costs more than the reduction of a 3- to 19-vector itself
_max = np.maximum.reduce
_all = np.logical_and.reduce
_any = np.logical_or.reduce


class SensorScreens:
    """The sensor screens of :class:`heavylift.core.safety.monitor.SafetyMonitor` (a mixin: it holds
    the screens' state, the monitor holds the settings, the mode and the fault record)."""

    settings: SafetySettings
    controller: Controller
    watch: ZmpWatch | None
    mode: SafetyMode
    outcome: SafetyOutcome
    _phase: str
    _lo: NDArray[np.float64]
    _hi: NDArray[np.float64]
    _dt: float
    joint_names: tuple[str, ...]
    _tau_prev: NDArray[np.float64] | None
    _tau_before: NDArray[np.float64] | None

    def _init_screens(self, settings: SafetySettings, n: int) -> None:
        """The screens' state for ``n`` joints."""
        self._addons = [SCREENS[name](self.controller, self._dt) for name in settings.screens]
        # encoders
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
        self._reaction: ReactionModel | None = None  # built at the first jump
        # the joint accelerations the encoders saw over the last period and the one before [rad/s²]
        self._qdot_seen: NDArray[np.float64] | None = None
        self._acc_seen = np.zeros(n)
        self._acc_before = np.zeros(n)
        self.own_reaction_jumps = 0  #: F/T jumps the robot's own torque steps explained [-]

    def fault(self, tick: int, t: float, kind: str, source: str, cause: str) -> None:
        raise NotImplementedError  # the monitor's

    # -- 1. sensors in --------------------------------------------------------------------------

    def screen(self, tick: int, t: float, robot: Any, q: NDArray[np.float64], qdot: NDArray[np.float64],
               wrench: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """Check the tick's readings; returns the ones the controller may use."""
        q_use, qdot_use = self._screen_encoders(tick, t, q, qdot)
        self._observe_acceleration(qdot_use)
        wrench_use = self._screen_ft(tick, t, getattr(robot, "wrench_sequence", None), wrench)
        if self._addons:  # the add-on screens (heavylift.core.safety.screen_registry), on what passed
            for addon in self._addons:
                found = addon.check(tick, t, q_use, qdot_use, wrench_use)
                if found is not None:
                    self.fault(tick, t, addon.kind, found[0], found[1])
        if self.watch is not None and not self._ft_failed:
            self.watch.measure(wrench_use)
        return q_use, qdot_use, wrench_use

    def _observe_acceleration(self, qdot: NDArray[np.float64]) -> None:
        """The joint accelerations over the last period, from the encoders' velocities [rad/s²]."""
        seen = self._qdot_seen
        if seen is None:
            self._qdot_seen = np.array(qdot, dtype=float)
            return
        before, self._acc_before = self._acc_before, self._acc_seen  # two buffers, turned each tick
        np.subtract(qdot, seen, out=before)
        before /= self._dt
        self._acc_seen = before
        seen[:] = qdot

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
            name = self.joint_names[j]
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
        # the farther past either end, every joint in one reduction (a NaN in q propagates as before)
        past = float(_max(np.maximum(np.subtract(self._lo, q), np.subtract(q, self._hi))))
        speed = float(_max(np.abs(qdot)))
        jump = float(_max(np.abs(q - self._q_prev)))
        return (past <= min(s.joint_overtravel, s.encoder_tolerance)
                and speed <= min(s.joint_velocity, s.encoder_rate)
                and jump <= s.encoder_rate * self._dt)

    def _check_motion(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
                      good: NDArray[np.bool_]) -> None:
        s = self.settings
        near = good & ((q < self._lo - s.joint_overtravel) | (q > self._hi + s.joint_overtravel))
        fast = good & (np.abs(qdot) > s.joint_velocity)
        for j in np.flatnonzero(near):
            name = self.joint_names[j]
            self.fault(tick, t, "joint_position", f"joint:{name}",
                       f"{name} at {q[j]:.4f} rad, more than {s.joint_overtravel} rad past its range "
                       f"{self._lo[j]:.3f} … {self._hi[j]:.3f} rad")
        for j in np.flatnonzero(fast):
            name = self.joint_names[j]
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
        if not _all(finite):
            names = ", ".join(FT_CHANNELS[i] for i in np.flatnonzero(~finite))
            self._ft_fault(tick, t, "ft_nan", f"F/T channel(s) {names} read {wrench[~finite][0]}")
            return self._ft_good
        magnitude = np.abs(wrench)  # one ufunc call for both halves (|x| is exact: the same values)
        force, torque = _max(magnitude[:3]), _max(magnitude[3:])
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
            self._same = self._same + 1 if _all(wrench == prev) else 0  # np.array_equal, without its checks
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
        if self._step_base is None and _any(jumped):
            jumped = self._unexplained_jump(wrench - prev)
        if self._step_base is None and _any(jumped):
            filled = self._ft_hist[: min(self._ft_count, len(self._ft_hist))]
            self._step_base = np.median(filled, axis=0) if len(filled) else np.array(prev, dtype=float)
            self._step_post = [np.array(wrench, dtype=float)]
            self._step_channels = jumped
        if self._step_base is None:
            self._ft_hist[self._ft_count % len(self._ft_hist)] = wrench
            self._ft_count += 1
        return False

    def _unexplained_jump(self, change: NDArray[np.float64]) -> NDArray[np.bool_]:
        """The channels whose change [N], [N·m] since the last sample is still a jump once the robot's
        own reaction to its last torque step is taken out (:mod:`heavylift.core.safety.reaction`).

        The reading of this tick was taken after the torques of the last tick acted: a step of
        those against the ones before (the friction compensator reversing its feed-forward as a
        joint's velocity changes sign, say) moves the sensor by m·J_c·M⁻¹·Δτ, a real wrench and no
        bias. Nor is a step the encoders saw in the joints' accelerations (a joint on its stop, an
        impact, the moments too): :meth:`ReactionModel.wrench_of_acceleration`. A bias, injected at this
        tick, cannot have moved the torques sent before it, nor the joints.
        """
        if self._reaction is None:
            self._reaction = ReactionModel(self.controller.robot)
        commanded = np.array(change, dtype=float)
        if self._tau_prev is not None and self._tau_before is not None:
            commanded[:3] -= self._reaction.force_step(self._tau_prev - self._tau_before)
        seen = np.array(change, dtype=float)
        seen -= self._reaction.wrench_of_acceleration(self._acc_seen - self._acc_before,
                                                      self.controller.robot.base_height)
        # a jump that either the torque step or the encoders' accelerations explain is the robot's own
        jumped: NDArray[np.bool_] = (np.abs(commanded) > self._step_jump) & (np.abs(seen) > self._step_jump)
        if not jumped.any():
            self.own_reaction_jumps += 1
        return jumped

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
