"""The balance guard's eye on the measured ZMP: slow the task down, pause it, resume, or give up.

The static prediction of :class:`heavylift.core.safety.BalanceGuard` (eq. 3 with the planner's
eq. 1/eq. 4 reference) says whether the rest of the plan *can* balance; it cannot see the
dynamics of the lift — the robot's CoM lagging its reference while the weight comes on, the
reaction of an acceleration (eq. 5). :class:`ZmpWatch` closes that gap with what a real robot
measures: the ZMP of the base F/T wrench,

    p_x = −(M_y + h·F_x)/F_z,   p_y = (M_x − h·F_y)/F_z   (:func:`heavylift.core.estimation.zmp.zmp_from_wrench`),

low-passed over ``filter_s``, and its margin to the support region's boundary: r − |p| on the
plate, the signed distance to the nearest edge of the soles' convex hull on feet
(:class:`heavylift.core.estimation.zmp.PolygonSupport`; the ankle sensors' wrenches summed into one,
:class:`heavylift.core.estimation.wrench_sum.FtArray`). It is the robot-only ZMP (the plate's own weight,
or the feet's below the ankle sensors, which the controller does not rely on, is not in it).

It acts on the task's clock, not on the controller: the sequencer's plan time advances at a
rate in [0, 1] (the palm targets move along the same path, slower, their velocities scaled by
the rate; ε of eq. 8 follows the plan clock):

* margin ≥ ``slow``: full speed (rate 1);
* ``pause`` < margin < ``slow``: the rate falls in proportion to the margin;
* margin ≤ ``pause``: the task pauses (rate 0) — the springs stop taking more weight, the
  smoothed CoM reference (eq. 6) catches up, and the ZMP comes back;
* it resumes as the margin recovers; the rate slews at most 1/``slow_down_s`` per second down
  and 1/``speed_up_s`` per second up, so the targets never stop or start with a jolt.

Unrecoverable, and the reason for an abort: a paused task whose margin has not recovered after
``pause_max_s``, or a margin below ``abort`` (the ZMP near or past the edge).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from heavylift.core.estimation.zmp import DiskSupport, SupportShape
from heavylift.exceptions import ParameterError

#: Below this F_z [N] the wrench says nothing about a ZMP (the robot is off the sensor).
MIN_FZ = 1.0


class ZmpWatch:
    """Measured-ZMP margin watch and the task's time scale.

    Args:
        radius: plate radius [m] (the support disk about the origin), unless ``support`` is given.
        sensor_height: height of the F/T sensor above the floor [m].
        dt: control period [s].
        filter_s: time constant of the first-order low-pass on the margin [s].
        slow: margin below which the task slows down [m].
        pause: margin at or below which it pauses [m] (<= ``slow``).
        abort: margin below which the case is unrecoverable [m] (< ``pause``).
        pause_max_s: a pause longer than this is unrecoverable [s].
        slow_down_s: shortest time for the rate to fall from 1 to 0 [s].
        speed_up_s: shortest time for the rate to rise from 0 to 1 [s].
        support: the support region the margin is measured to (default: the disk of ``radius``).
    """

    def __init__(self, radius: float | None, sensor_height: float, dt: float, filter_s: float, slow: float,
                 pause: float, abort: float, pause_max_s: float, slow_down_s: float = 0.2, speed_up_s: float = 1.0,
                 support: SupportShape | None = None) -> None:
        if support is None:
            if radius is None:
                raise ParameterError("ZmpWatch needs a radius or a support region")
            support = DiskSupport(radius)
        self.support = support
        self.radius = radius
        self.h = sensor_height
        self.dt = dt
        self.slow, self.pause, self.abort_margin = slow, pause, abort
        self.pause_max_s = pause_max_s
        self._alpha = dt / (filter_s + dt)
        self._down = dt / slow_down_s
        self._up = dt / speed_up_s
        self.rate = 1.0  #: plan time advanced per unit of time, this tick [-]
        self.lag = 0.0  #: plan time lost so far [s]
        self.margin = math.nan  #: low-passed measured margin [m]
        self.margin_min = math.inf
        self.slowed_s = 0.0
        self.paused_s = 0.0
        self._paused_since = math.nan

    def plan_time(self, t: float) -> float:
        """Advance the plan clock by one tick at the current rate; the plan time at ``t`` [s]."""
        if self.rate < 1.0:
            self.lag += (1.0 - self.rate) * self.dt
        # with no slow-down ever, the plan time is t itself, bit for bit
        return t - self.lag if self.lag else t

    def measure(self, wrench: NDArray[np.float64]) -> None:
        """Take one F/T sample (F [N], M [N·m] the plate exerts on the robot, at the sensor)."""
        fz = float(wrench[2])
        if not fz > MIN_FZ:
            return
        px = -(float(wrench[4]) + self.h * float(wrench[0])) / fz
        py = (float(wrench[3]) - self.h * float(wrench[1])) / fz
        margin = float(self.support.margin((px, py)))
        if math.isnan(self.margin):
            self.margin = margin
        else:
            self.margin += self._alpha * (margin - self.margin)

    def target_rate(self) -> float:
        """The rate the margin asks for [-]."""
        m = self.margin
        if math.isnan(m) or m >= self.slow:
            return 1.0
        if m <= self.pause:
            return 0.0
        return (m - self.pause) / (self.slow - self.pause)

    def update(self, t: float) -> str | None:
        """Set the next tick's rate from the margin; None, or why the case is unrecoverable."""
        m = self.margin
        if math.isnan(m):
            return None
        self.margin_min = min(self.margin_min, m)
        if m < self.abort_margin:
            return (f"balance guard: the measured ZMP margin inside {self.support.describe()} fell to {m:+.4f} m "
                    f"(below {self.abort_margin:+.3f} m): task aborted")
        target = self.target_rate()
        if target < self.rate:
            self.rate = max(target, self.rate - self._down)
        else:
            self.rate = min(target, self.rate + self._up)
        if self.rate < 1.0:
            self.slowed_s += self.dt
        if self.rate <= 0.0:
            self.paused_s += self.dt
            if math.isnan(self._paused_since):
                self._paused_since = t
            elif t - self._paused_since >= self.pause_max_s:
                return (f"balance guard: the task paused for {self.pause_max_s:g} s and the measured ZMP margin "
                        f"stayed at {m:.3f} m (resumes above {self.pause:.3f} m): task aborted")
        else:
            self._paused_since = math.nan
        return None

    def release(self) -> None:
        """Full speed from now on (an abort's way back, or the safe state)."""
        self.rate = 1.0
