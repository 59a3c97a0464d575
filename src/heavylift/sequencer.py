"""Task sequencing (SPEC.md item 8): palm targets that move between the rows of a task table.

A sequence is a list of segments, each a smooth (minimum-jerk) move of stated duration to new
palm targets followed by a hold, or a circle traced by both palms (the paper's Sec. 4.2 test).
Targets are world-frame positions; the scenario loader resolves object-relative ones.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ParameterError

SIDES = ("left", "right")


def minimum_jerk(s: float) -> tuple[float, float]:
    """Minimum-jerk blend 10s³ − 15s⁴ + 6s⁵ and its derivative d/ds, for s in [0, 1] [-]."""
    s = min(max(s, 0.0), 1.0)
    s2 = s * s
    return s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - 2.0 * s + s2)


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about the world y axis by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


#: Palm orientation of every task in the paper: fingers forward (+x), palm normals facing each
#: other along y (the palm frame's z axis points along the fingers, its y axis out of the palm).
FINGERS_FORWARD = rotation_y(-math.pi / 2)


@dataclass(frozen=True)
class Segment:
    """One step of a task table.

    Attributes:
        phase: label logged with every tick (approach, grasp, lift, hold, circle, ...).
        left, right: palm targets at the end of the move [m] (None: stay where the last one ended).
        move: duration of the minimum-jerk move [s] (0 for a pure hold).
        hold: time spent at the targets after the move [s].
        circle: for a circle segment, (x_c, z_c, diameter [m], period [s], turns, y [m]).
    """

    phase: str
    left: tuple[float, float, float] | None = None
    right: tuple[float, float, float] | None = None
    move: float = 0.0
    hold: float = 0.0
    circle: tuple[float, float, float, float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.move < 0 or self.hold < 0 or not math.isfinite(self.move + self.hold):
            raise ParameterError(f"segment '{self.phase}': move and hold must be >= 0 s")
        if self.circle is not None:
            _, _, diameter, period, turns, _ = self.circle
            if diameter <= 0 or period <= 0 or turns <= 0:
                raise ParameterError(f"segment '{self.phase}': circle diameter, period and turns must be > 0")

    @property
    def duration(self) -> float:
        if self.circle is not None:
            return self.circle[3] * self.circle[4] + self.hold
        return self.move + self.hold


@dataclass
class _Compiled:
    start_time: float
    segment: Segment
    start: dict[str, NDArray[np.float64]]
    end: dict[str, NDArray[np.float64]]


class TaskSequencer:
    """Desired palm positions and velocities against time.

    Args:
        segments: the task table.
        start: palm positions at t = 0 [m], keyed by side.
        rotation: the palm orientation held throughout (3x3).
    """

    def __init__(
        self,
        segments: Sequence[Segment],
        start: dict[str, NDArray[np.float64]],
        rotation: NDArray[np.float64] = FINGERS_FORWARD,
    ) -> None:
        if not segments:
            raise ParameterError("a task sequence needs at least one segment")
        self.rotation = {side: np.array(rotation, dtype=float) for side in SIDES}
        self._segments: list[_Compiled] = []
        here = {side: np.asarray(start[side], dtype=float).copy() for side in SIDES}
        t = 0.0
        for seg in segments:
            begin = {side: here[side].copy() for side in SIDES}
            if seg.circle is not None:
                end = {side: self._circle_point(seg, side, 0.0)[0] for side in SIDES}
            else:
                end = {side: (np.asarray(getattr(seg, side), dtype=float) if getattr(seg, side) is not None
                              else here[side].copy()) for side in SIDES}
            self._segments.append(_Compiled(t, seg, begin, end))
            here = end
            t += seg.duration
        self.duration = t
        self._position = {side: np.zeros(3) for side in SIDES}
        self._velocity = {side: np.zeros(3) for side in SIDES}

    @property
    def segments(self) -> list[Segment]:
        return [c.segment for c in self._segments]

    def phase_starts(self) -> list[tuple[float, str]]:
        """(start time [s], phase) of every segment."""
        return [(c.start_time, c.segment.phase) for c in self._segments]

    @staticmethod
    def _circle_point(seg: Segment, side: str, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        assert seg.circle is not None
        xc, zc, diameter, period, _, y = seg.circle
        r, w = diameter / 2, 2 * math.pi / period
        # start at the circle's near point (x_c - r) and go over the top, as a hand lifting away
        angle = math.pi - w * t
        sign = 1.0 if side == "left" else -1.0
        pos = np.array([xc + r * math.cos(angle), sign * y, zc + r * math.sin(angle)])
        vel = np.array([r * w * math.sin(angle), 0.0, -r * w * math.cos(angle)])
        return pos, vel

    def segment_at(self, t: float) -> _Compiled:
        for compiled in reversed(self._segments):
            if t >= compiled.start_time:
                return compiled
        return self._segments[0]

    def sample(self, t: float) -> tuple[str, dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
        """(phase, positions [m], velocities [m/s]) of the palm targets at time ``t`` [s]."""
        compiled = self.segment_at(t)
        seg, local = compiled.segment, t - compiled.start_time
        for side in SIDES:
            if seg.circle is not None:
                span = seg.circle[3] * seg.circle[4]
                pos, vel = self._circle_point(seg, side, min(local, span))
                if local > span:
                    vel = np.zeros(3)
            elif seg.move > 0 and local < seg.move:
                blend, rate = minimum_jerk(local / seg.move)
                delta = compiled.end[side] - compiled.start[side]
                pos = compiled.start[side] + blend * delta
                vel = delta * (rate / seg.move)
            else:
                pos, vel = compiled.end[side], np.zeros(3)
            self._position[side][:] = pos
            self._velocity[side][:] = vel
        return seg.phase, self._position, self._velocity
