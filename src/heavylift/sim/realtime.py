"""Real-time mode: the closed loop paced to the wall clock at its control rate, its deadlines kept.

``heavylift run … --realtime`` runs each tick (controller, safety layer, log, physics step) at
most once per period on an absolute wall-clock grid: tick k is due by t₀ + (k + 1)·T, T the
control period (1 ms at 1 kHz). A tick that ends after its deadline is a missed deadline; the next
one starts at once, so a late tick is caught up rather than the schedule drifting. A tick more
than one whole period late re-anchors the grid at its end (the time lost is not made up in a
burst of back-to-back ticks) and is counted as a resync. What a user measures here, tick latency
and missed deadlines, is what decides whether the controller keeps up on hardware.

The pacing sleeps, it does not spin (the machine is shared): ``time.sleep`` on Linux oversleeps
by some 50–100 µs, which shows as wake-up lateness, not as a missed deadline, unless it pushes
the tick past its deadline.

An equivalent of ``loop_rate_limiters.RateLimiter``, written out because that limiter re-arms
each period from the moment it wakes (``next_tick = now + period``): every oversleep then delays
the whole schedule and a 1 kHz loop runs measurably slower than 1 kHz, while the deadlines it
would report are relative to its own drifting clock.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable

import numpy as np

__all__ = ["DeadlineStats", "WallClockPacer"]

#: Percentiles of the tick latency reported in ``summary.json`` [%].
PERCENTILES = (50, 90, 99, 99.9)


class DeadlineStats:
    """Tick latencies [s] and missed deadlines of a paced loop, from whatever clock gave the times.

    Args:
        period_s: the control period T [s]; > 0.
    """

    def __init__(self, period_s: float) -> None:
        if not (math.isfinite(period_s) and period_s > 0):
            raise ValueError(f"period_s must be > 0 and finite, got {period_s}")
        self.period_s = float(period_s)
        self._latency: list[float] = []
        self._wake: list[float] = []
        self.missed = 0
        self.resyncs = 0
        self.worst_overrun_s = 0.0

    def record(self, start: float, end: float, deadline: float, due: float) -> None:
        """One tick that began at ``start`` and ended at ``end``, due to start at ``due`` and to end
        by ``deadline`` (all [s], one clock)."""
        self._latency.append(end - start)
        self._wake.append(max(0.0, start - due))
        if end > deadline:
            self.missed += 1
            self.worst_overrun_s = max(self.worst_overrun_s, end - deadline)

    @property
    def ticks(self) -> int:
        return len(self._latency)

    def summary(self) -> dict[str, Any]:
        """The ``realtime`` block of ``summary.json``: rate, ticks, missed deadlines, latency
        percentiles [µs] (from wake-up to the end of the tick's work, physics step included)."""
        n = self.ticks
        latency = np.array(self._latency) * 1e6
        wake = np.array(self._wake) * 1e6

        def percentiles(values: np.ndarray) -> dict[str, float | None]:
            out: dict[str, float | None] = {f"p{p:g}": None for p in PERCENTILES}
            out["max"] = None
            if len(values):
                out.update({f"p{p:g}": float(np.percentile(values, p)) for p in PERCENTILES})
                out["max"] = float(values.max())
            return out

        return {
            "rate_hz": 1.0 / self.period_s,
            "period_us": self.period_s * 1e6,
            "ticks": n,
            "missed_deadlines": self.missed,
            "missed_fraction": self.missed / n if n else 0.0,
            "worst_overrun_us": self.worst_overrun_s * 1e6,
            "resyncs": self.resyncs,
            "tick_latency_us": percentiles(latency),
            "wake_lateness_us": percentiles(wake),
        }


class WallClockPacer:
    """Paces a loop to an absolute grid of period ``period_s`` [s] on ``clock``.

    Call :meth:`start` once, then :meth:`tick_done` at the end of every tick's work: it records
    the tick and sleeps until the next one is due. ``clock`` and ``sleep`` default to
    ``time.perf_counter`` and ``time.sleep``; tests pass a fake pair.
    """

    def __init__(self, period_s: float, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], Any] = time.sleep) -> None:
        self.stats = DeadlineStats(period_s)
        self.period_s = self.stats.period_s
        self._clock = clock
        self._sleep = sleep
        self._origin = math.nan
        self._k = 0
        self._tick_start = math.nan

    def start(self) -> None:
        """The first tick starts now."""
        self._origin = self._tick_start = self._clock()
        self._k = 0

    def tick_done(self) -> None:
        """The tick's work is done: record it, then wait for the next tick's start on the grid."""
        if math.isnan(self._origin):
            raise RuntimeError("WallClockPacer.start() was not called")
        end = self._clock()
        due = self._origin + self._k * self.period_s
        deadline = due + self.period_s
        self.stats.record(self._tick_start, end, deadline, due)
        self._k += 1
        if end > deadline + self.period_s:  # a whole period behind: re-anchor instead of bursting
            self._origin, self._k = end, 0
            self.stats.resyncs += 1
            self._tick_start = end
            return
        if end < deadline:
            self._sleep(deadline - end)
        self._tick_start = self._clock()
