"""Task sequencing (docs/design.md, "Task sequencing"): palm targets that move between the rows of a task table.

A sequence is a list of segments, each a smooth (minimum-jerk) move of stated duration to new
palm targets followed by a hold, or a circle traced by both palms (the paper's Sec. 4.2 test).
Targets are world-frame positions; the scenario loader resolves object-relative ones.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Sequence

import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ParameterError

SIDES = ("left", "right")


class Circle(NamedTuple):
    """A circle segment's path: the palms' midpoint turns in the x-z plane (paper Sec. 4.2)."""

    x: float  #: centre x [m]
    z: float  #: centre z [m]
    diameter: float  #: [m]
    period: float  #: one turn [s]
    turns: float  #: full-speed turns [-]
    y: float  #: each palm's |y| [m]


def minimum_jerk(s: float) -> tuple[float, float]:
    """Minimum-jerk blend [-] 10s³ − 15s⁴ + 6s⁵ and its derivative d/ds, for s in [0, 1]."""
    s = min(max(s, 0.0), 1.0)
    s2 = s * s
    return s2 * s * (10.0 - 15.0 * s + 6.0 * s2), 30.0 * s2 * (1.0 - 2.0 * s + s2)


def minimum_jerk_integral(s: float) -> float:
    """∫₀ˢ of the minimum-jerk blend: 2.5s⁴ − 3s⁵ + s⁶, for s in [0, 1] (equals ½ at s = 1) [-]."""
    s = min(max(s, 0.0), 1.0)
    s4 = s ** 4
    return s4 * (2.5 - 3.0 * s + s * s)


def rotation_y(angle: float) -> NDArray[np.float64]:
    """Rotation matrix about the world y axis by ``angle`` [rad]."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


#: Palm orientation of every task in the paper: fingers forward (+x), palm normals facing each
#: other along y (the palm frame's z axis points along the fingers, its y axis out of the palm).
FINGERS_FORWARD = rotation_y(-math.pi / 2)
#: The palm frame :data:`FINGERS_FORWARD` is written for: fingers along its −z axis, the pad's
#: outward normal along −y (left palm) or +y (right palm).
FINGER_AXIS = np.array([0.0, 0.0, -1.0])
NORMAL_AXIS = {"left": np.array([0.0, -1.0, 0.0]), "right": np.array([0.0, 1.0, 0.0])}


def palm_orientation(side: str, finger: NDArray[np.float64], normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """The paper's fingers-forward target for a palm whose fingers point along ``finger`` and whose
    pad faces ``normal`` in its own frame (both unit, orthogonal; from the robot's mapping).

    :data:`FINGERS_FORWARD` times the change of basis from that palm frame to the one it is
    written for (:data:`FINGER_AXIS`, :data:`NORMAL_AXIS`); entries within 1e-12 of an integer
    are taken as that integer, so an axis-aligned mapping gets an exact permutation (and a palm
    already in that frame gets :data:`FINGERS_FORWARD` itself).
    """
    ref = np.column_stack([FINGER_AXIS, NORMAL_AXIS[side], np.cross(FINGER_AXIS, NORMAL_AXIS[side])])
    own = np.column_stack([finger, normal, np.cross(finger, normal)])
    change = ref @ own.T
    rounded = np.round(change)
    near = np.abs(change - rounded) < 1e-12
    change[near] = rounded[near]
    if np.array_equal(change, np.eye(3)):
        return FINGERS_FORWARD.copy()
    return np.asarray(FINGERS_FORWARD @ change)


def _quaternion(rotation: NDArray[np.float64]) -> NDArray[np.float64]:
    """Unit quaternion (w, x, y, z) of a rotation matrix [-] (Shepperd's method, the largest pivot)."""
    r = rotation
    trace = r[0, 0] + r[1, 1] + r[2, 2]
    if trace > 0:
        w = math.sqrt(1.0 + trace) * 2
        q = [0.25 * w, (r[2, 1] - r[1, 2]) / w, (r[0, 2] - r[2, 0]) / w, (r[1, 0] - r[0, 1]) / w]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        w = math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k]) * 2
        q = [0.0] * 4
        q[0] = (r[k, j] - r[j, k]) / w
        q[1 + i], q[1 + j], q[1 + k] = 0.25 * w, (r[j, i] + r[i, j]) / w, (r[k, i] + r[i, k]) / w
    out = np.asarray(q)
    return out / np.linalg.norm(out)


def _rotation(q: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation matrix of a unit quaternion (w, x, y, z) [-]."""
    w, x, y, z = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def rotation_blend(start: NDArray[np.float64], end: NDArray[np.float64], s: float) -> NDArray[np.float64]:
    """The rotation a fraction ``s`` in [0, 1] of the way from ``start`` to ``end`` along the
    shortest arc (quaternion slerp) [-]: ``start`` at 0, ``end`` at 1."""
    q0, q1 = _quaternion(start), _quaternion(end)
    dot = float(q0 @ q1)
    if dot < 0:  # the shorter way round
        q1, dot = -q1, -dot
    if dot > 1 - 1e-12:
        return np.asarray(end, dtype=float).copy() if s >= 1 else _rotation(q0 + s * (q1 - q0))
    angle = math.acos(dot)
    q = (math.sin((1 - s) * angle) * q0 + math.sin(s * angle) * q1) / math.sin(angle)
    return _rotation(q / np.linalg.norm(q))


@dataclass(frozen=True)
class Segment:
    """One step of a task table.

    Attributes:
        phase: label logged with every tick (approach, grasp, lift, hold, circle, ...).
        left, right: palm targets at the end of the move [m] (None: stay where the last one ended).
        move: duration of the minimum-jerk move [s] (0 for a pure hold).
        hold: time spent at the targets after the move [s].
        circle: for a circle segment, its :class:`Circle` (a plain 6-tuple in that order is accepted).
        ramp: for a circle segment, the smooth start and stop [s]: the angular speed rises from
            0 to 2π/period along a minimum-jerk profile over ``ramp`` before the turns, and
            falls back to 0 the same way after them (each ramp covers ramp/(2·period) of a turn).
        grip: gripper command from the segment's start on, ``"open"`` or ``"close"`` (None: keep
            the last one); the fingers take the time the gripper needs, so close in a hold.
    """

    phase: str
    left: tuple[float, float, float] | None = None
    right: tuple[float, float, float] | None = None
    move: float = 0.0
    hold: float = 0.0
    circle: Circle | None = None  # a plain 6-tuple is turned into a Circle (__post_init__)
    ramp: float = 0.0
    grip: str | None = None

    def __post_init__(self) -> None:
        if self.circle is not None and not isinstance(self.circle, Circle):
            object.__setattr__(self, "circle", Circle(*self.circle))
        if self.grip not in (None, "open", "close"):
            raise ParameterError(f"segment '{self.phase}': grip must be 'open' or 'close', got {self.grip!r}")
        if self.move < 0 or self.hold < 0 or not math.isfinite(self.move + self.hold):
            raise ParameterError(f"segment '{self.phase}': move and hold must be >= 0 s")
        if self.ramp < 0 or not math.isfinite(self.ramp):
            raise ParameterError(f"segment '{self.phase}': circle ramp must be >= 0 s")
        if self.circle is not None:
            diameter, period, turns = self.circle.diameter, self.circle.period, self.circle.turns
            if diameter <= 0 or period <= 0 or turns <= 0:
                raise ParameterError(f"segment '{self.phase}': circle diameter, period and turns must be > 0")

    @property
    def circle_span(self) -> float:
        """Time the palms spend on the circle: ramp up, the turns, ramp down [s] (0 if no circle)."""
        if self.circle is None:
            return 0.0
        return self.circle.period * self.circle.turns + 2.0 * self.ramp

    @property
    def duration(self) -> float:
        if self.circle is not None:
            return self.circle_span + self.hold
        return self.move + self.hold


@dataclass
class _Compiled:
    start_time: float
    segment: Segment
    start: dict[str, NDArray[np.float64]]
    end: dict[str, NDArray[np.float64]]
    #: end − start per side, computed once (the move's direction and length) [m]
    delta: dict[str, NDArray[np.float64]] = field(init=False)

    def __post_init__(self) -> None:
        self.delta = {side: self.end[side] - self.start[side] for side in self.start}


class TaskSequencer:
    """Desired palm positions and velocities against time.

    Args:
        segments: the task table.
        start: palm positions at t = 0 [m], keyed by side.
        rotation: the palm orientation held throughout (3x3), or one per side.
        start_rotation: the palms' orientation at t = 0, one per side (None: none). Given, the
            target turns from it to ``rotation`` along the first segment that moves (a minimum-jerk
            blend of the shortest arc), instead of asking the whole turn at once: a forearm hold's
            pads start far from their target orientation (docs/grasp.md).
    """

    def __init__(
        self,
        segments: Sequence[Segment],
        start: dict[str, NDArray[np.float64]],
        rotation: NDArray[np.float64] | Mapping[Any, NDArray[np.float64]] = FINGERS_FORWARD,
        start_rotation: Mapping[Any, NDArray[np.float64]] | None = None,
    ) -> None:
        if not segments:
            raise ParameterError("a task sequence needs at least one segment")
        per_side = rotation if isinstance(rotation, Mapping) else dict.fromkeys(SIDES, rotation)
        self.rotation = {side: np.array(per_side[side], dtype=float) for side in SIDES}
        self._turn: tuple[float, float, dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]] | None = None
        if start_rotation is not None:
            first = self._first_move(segments)
            end = {side: self.rotation[side].copy() for side in SIDES}
            begin = {side: np.array(start_rotation[side], dtype=float) for side in SIDES}
            self._turn = (first[0], first[1], begin, end)
            self.rotation.update({side: begin[side].copy() for side in SIDES})
        self._turned = 0.0  # the turn's blend in force in :attr:`rotation` [-]
        self._segments: list[_Compiled] = []
        here = {side: np.asarray(start[side], dtype=float).copy() for side in SIDES}
        t = 0.0
        for seg in segments:
            begin = {side: here[side].copy() for side in SIDES}
            if seg.circle is not None:
                end = {side: self.circle_point(seg, side, 0.0)[0] for side in SIDES}
            else:
                end = {side: (np.asarray(getattr(seg, side), dtype=float) if getattr(seg, side) is not None
                              else here[side].copy()) for side in SIDES}
            self._segments.append(_Compiled(t, seg, begin, end))
            here = end
            t += seg.duration
        self.duration = t
        self._position = {side: np.zeros(3) for side in SIDES}
        self._velocity = {side: np.zeros(3) for side in SIDES}
        #: the segment whose hold the targets hold now (end positions, zero velocities): sampling
        #: it again writes nothing (callers may scale the velocities in place: zeros stay zeros)
        self._holding: _Compiled | None = None

    @staticmethod
    def _first_move(segments: Sequence[Segment]) -> tuple[float, float]:
        """(start [s], duration [s]) of the first segment that moves (a move or a circle's ramp)."""
        t = 0.0
        for seg in segments:
            span = seg.move if seg.circle is None else max(seg.ramp, 1e-9)
            if span > 0:
                return t, span
            t += seg.duration
        return t, 1e-9

    def _turn_rotation(self, t: float) -> None:
        """Set :attr:`rotation` on the start-to-target turn at time ``t`` [s]: the start before it,
        the target after it. New arrays whenever the value changes, so a reader that keys on the
        arrays sees the change; any ``t`` in any order."""
        assert self._turn is not None
        start, span, begin, end = self._turn
        s = minimum_jerk((t - start) / span)[0]
        if s == self._turned:
            return
        self._turned = s
        for side in SIDES:
            if s <= 0:
                self.rotation[side] = begin[side].copy()
            elif s >= 1:
                self.rotation[side] = end[side].copy()
            else:
                self.rotation[side] = rotation_blend(begin[side], end[side], s)

    @property
    def segments(self) -> list[Segment]:
        return [c.segment for c in self._segments]

    def grip_command(self, t: float) -> bool | None:
        """The gripper command in force at time ``t`` [s]: True closed, False open, None never given."""
        closed = None
        for compiled in self._segments:
            if compiled.start_time > t:
                break
            if compiled.segment.grip is not None:
                closed = compiled.segment.grip == "close"
        return closed

    def phase_starts(self) -> list[tuple[float, str]]:
        """(start time [s], phase) of every segment."""
        return [(c.start_time, c.segment.phase) for c in self._segments]

    @staticmethod
    def circle_progress(seg: Segment, t: float) -> tuple[float, float]:
        """Angle travelled along the circle [rad] and its rate [rad/s], ``t`` [s] into the segment.

        Full speed ω = 2π/period between the ramps; within a ramp the speed is ω times the
        minimum-jerk blend, so the palms' target starts and stops with zero velocity and
        acceleration, and its angle is ω times the blend's integral.
        """
        assert seg.circle is not None
        period, turns = seg.circle.period, seg.circle.turns
        w, ramp, cruise = 2 * math.pi / period, seg.ramp, period * turns
        t = min(max(t, 0.0), seg.circle_span)
        if ramp > 0 and t < ramp:
            return w * ramp * minimum_jerk_integral(t / ramp), w * minimum_jerk(t / ramp)[0]
        if ramp > 0 and t > ramp + cruise:
            left = seg.circle_span - t  # time to the stop, mirrored ramp
            return w * (ramp + cruise) - w * ramp * minimum_jerk_integral(left / ramp), w * minimum_jerk(left / ramp)[0]
        return w * (t - ramp / 2), w

    @staticmethod
    def circle_point(seg: Segment, side: str, t: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        assert seg.circle is not None
        xc, zc, diameter, y = seg.circle.x, seg.circle.z, seg.circle.diameter, seg.circle.y
        r = diameter / 2
        travelled, rate = TaskSequencer.circle_progress(seg, t)
        # start at the circle's near point (x_c - r) and go over the top, as a hand lifting away
        angle = math.pi - travelled
        sign = 1.0 if side == "left" else -1.0
        pos = np.array([xc + r * math.cos(angle), sign * y, zc + r * math.sin(angle)])
        vel = np.array([r * rate * math.sin(angle), 0.0, -r * rate * math.cos(angle)])
        return pos, vel

    def segment_at(self, t: float) -> _Compiled:
        for compiled in reversed(self._segments):
            if t >= compiled.start_time:
                return compiled
        return self._segments[0]

    def sample(self, t: float) -> tuple[str, dict[str, NDArray[np.float64]], dict[str, NDArray[np.float64]]]:
        """(phase, positions [m], velocities [m/s]) of the palm targets at time ``t`` [s].

        The returned arrays are the sequencer's own, rewritten by the next call: do not keep them.
        """
        if self._turn is not None:
            self._turn_rotation(t)
        compiled = self.segment_at(t)
        seg, local = compiled.segment, t - compiled.start_time
        if seg.circle is None and not (seg.move > 0 and local < seg.move):  # a hold: end, at rest
            if compiled is not self._holding:
                for side in SIDES:
                    self._position[side][:] = compiled.end[side]
                    self._velocity[side][:] = 0.0
                self._holding = compiled
            return seg.phase, self._position, self._velocity
        self._holding = None
        if seg.circle is None:  # a minimum-jerk move: start + blend·Δ, Δ·rate/T (the same products)
            blend, rate = minimum_jerk(local / seg.move)
            speed = rate / seg.move
            for side in SIDES:
                delta, pos = compiled.delta[side], self._position[side]
                np.multiply(blend, delta, out=pos)
                pos += compiled.start[side]
                np.multiply(delta, speed, out=self._velocity[side])
            return seg.phase, self._position, self._velocity
        for side in SIDES:
            span = seg.circle_span
            pos, vel = self.circle_point(seg, side, min(local, span))
            if local > span:
                vel = np.zeros(3)
            self._position[side][:] = pos
            self._velocity[side][:] = vel
        return seg.phase, self._position, self._velocity

    def abort(self, t: float, min_move: float = 1.0, pause: float = 0.5, grip_time: float = 1.0,
              final_hold: float = 1.0, phase: str = "abort") -> list[tuple[float, float, float, float]]:
        """Replace the plan from time ``t`` [s] on by the way back: every move made so far, undone.

        The moves are retraced in reverse order from the targets of time ``t``, each as a
        minimum-jerk move as long as it took (at least ``min_move``) followed by ``pause``: for a
        pick-up that lowers the object back onto its support, releases it (undoing the squeeze)
        and retreats to the start pose. A gripper command met on the way back is undone too,
        in a hold of ``grip_time``. A final hold of ``final_hold`` ends the new plan.

        Returns:
            Per move of the way back: (its start [s], its duration [s], the plan time it leaves
            from [s], the plan time it returns to [s]), so a caller can retrace other schedules
            of the plan (such as ε of eq. 8) along with it.
        """
        self.sample(t)
        here = {side: self._position[side].copy() for side in SIDES}
        done = [c for c in self._segments if c.start_time <= t]
        way_back: list[_Compiled] = []
        moves: list[tuple[float, float, float, float]] = []
        clock = t
        for index in range(len(done) - 1, -1, -1):
            compiled = done[index]
            seg = compiled.segment
            if seg.grip is not None:
                before = next((c.segment.grip for c in reversed(done[:index]) if c.segment.grip is not None), "open")
                if before != seg.grip:
                    way_back.append(_Compiled(clock, Segment(phase, hold=grip_time, grip=before), here, here))
                    clock += grip_time
            span = seg.circle_span if seg.circle is not None else seg.move
            elapsed = min(t - compiled.start_time, span)
            target = {side: compiled.start[side].copy() for side in SIDES}
            if elapsed <= 0 or all(np.allclose(target[s], here[s], atol=1e-9) for s in SIDES):
                continue
            duration = max(min_move, elapsed)
            back = Segment(phase, left=tuple(target["left"]), right=tuple(target["right"]), move=duration, hold=pause)
            way_back.append(_Compiled(clock, back, here, target))
            moves.append((clock, float(duration), compiled.start_time + elapsed, compiled.start_time))
            clock += back.duration
            here = target
        way_back.append(_Compiled(clock, Segment(phase, hold=final_hold), here, here))
        self._segments = done + way_back
        self.duration = clock + final_hold
        return moves
