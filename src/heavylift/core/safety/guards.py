"""Watches of the tick's estimate that start a careful abort: the balance guard (the ZMP the lift
would need, against the plate) and the slip detector (the held mass estimate drifting)."""

from __future__ import annotations

import bisect
import math

import numpy as np

from heavylift.core.control.protocol import Controller
from heavylift.core.planning.com_planners import compensated_reference
from heavylift.core.planning.sequencer import TaskSequencer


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
        radius: front edge of the support region, x [m]: the plate's radius, or the front edge of
            the soles' convex hull (``region`` then names it in the messages).
        margin: ZMP margin kept while holding [m].
        com_x_min: the farthest back the robot's own CoM gets [m].
        holding_kg: estimated mass from which an object counts as held [kg].
        persist_ticks: ticks in a row the prediction must be past the limit (the estimate's
            bump when a joint reaches its stop must not abort a feasible lift) [-].
        sample_s: period at which the plan is sampled [s].
        region: the region in words for the messages (None: the plate of ``radius``).
    """

    def __init__(self, controller: Controller, sequencer: TaskSequencer, radius: float, margin: float,
                 com_x_min: float, holding_kg: float, persist_ticks: int = 1, sample_s: float = 0.05,
                 region: str | None = None) -> None:
        self.controller = controller
        self.region = region
        self.persist_ticks = max(1, persist_ticks)
        self._over = 0
        self.radius = radius
        self.margin = margin
        self.com_x_min = com_x_min
        self.holding_kg = holding_kg
        times = np.arange(0.0, sequencer.duration + sample_s, sample_s)
        xs = np.array([0.5 * (p["left"][0] + p["right"][0]) for p in (sequencer.sample(t)[1] for t in times)])
        # Python lists for the per-tick look-up: bisect on a list of floats finds the index
        # np.searchsorted(side="left") finds (times sorted, t a float), in a tenth of its time
        self._times: list[float] = times.tolist()
        self._ahead: list[float] = np.maximum.accumulate(xs[::-1])[::-1].tolist()  # largest x from each sample on
        self.margin_min = math.inf

    def x_ahead(self, t: float) -> float:
        """Largest palm-midpoint x of the plan from time ``t`` [s] on [m]."""
        i = bisect.bisect_left(self._times, t)
        i = max(0, i - 1)  # the sample at or before t covers the move in progress
        return self._ahead[i]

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
        edge = (f"plate radius {self.radius} m" if self.region is None
                else f"front edge x {self.radius:.3f} m of {self.region}")
        outside = f"the {self.radius} m plate" if self.region is None else self.region
        if holding:
            return (f"balance guard: holding {m_obj:.1f} kg (estimated) at x_obj {x:.2f} m the ZMP would reach "
                    f"x {zmp:.3f} m, past {limit:.3f} m ({edge} less the {self.margin} m "
                    "margin): lift aborted, object set back down")
        if self.controller.planner is None:
            return (f"balance guard: with no CoM task the robot's CoM is at x {zmp:.3f} m, outside "
                    f"{outside}: task refused")
        return (f"balance guard: the plan takes the palms to x_obj {x:.2f} m, where the CoM would be at x {zmp:.3f} m, "
                f"outside {outside}: task refused")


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
