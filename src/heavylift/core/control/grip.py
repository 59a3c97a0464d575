"""Grip from the estimated mass: the squeeze's normal force follows eq. 5's estimate (docs/grasp.md).

Eq. 8 squeezes with the palm springs alone: the task puts the palm (or forearm pad) targets past
the box faces, and the normal force is the stiffness times how far they lie past — about 30 N on
TALOS's pick-up, whatever the box weighs. With ``grasp.squeeze: estimate`` the squeeze is a force
instead, sized for the load the controller believes it holds:

    N = s · m̂ · g / (2 μ)                                          [N] per pad

with m̂ the F/T mass estimate (eq. 5; the largest seen since the grasp closed, so a dip does not
loosen the grip), μ the friction coefficient the grip *assumes* (``grasp.friction``: a lower bound
the user knows, never the plant's) and s > 1 the safety factor. N starts at ``grasp.initial_force``
and rises at most ``grasp.force_rate`` [N/s]; a slip (the estimate falling ``grasp.slip_fraction``
below the held value: the box slides out and the sensor sees less of it) multiplies s by
``grasp.slip_gain`` for the rest of the hold. N is capped per tick by what the arms can press at
their current pose: the largest squeeze whose joint torques, added to the rest of eq. 8's command,
stay within ``grasp.torque_headroom`` of every arm joint's limit (:func:`squeeze_capacity`).

The force acts only on the squeeze (the two pads' inward normals, their difference mode): the
common mode of the two springs still holds the box and pads where the task puts them. It takes over
from the spring smoothly as the pads are blocked short of their targets (the squeeze error from
``d_0`` to ``2·d_0``, ``grasp.contact_band``): in free motion the springs alone move the hands.

The rule never reads the true mass or a contact force: m̂ is the controller's estimate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ParameterError
from heavylift.core.constants import GRAVITY



@dataclass(frozen=True)
class GripSettings:
    """The grip rule's parameters (a scenario's ``grasp`` section).

    Attributes:
        friction: μ the rule assumes between pad and box [-] (> 0).
        safety_factor: s of N = s·m̂·g/(2μ) [-] (> 1).
        initial_force: N before any weight is sensed [N] (≥ 0).
        force_rate: the most N rises per second [N/s] (> 0).
        slip_fraction: relative fall of the estimate below the held value that is a slip [-].
        slip_gain: s is multiplied by this on each slip [-] (≥ 1), up to ``max_slips`` times.
        max_slips: slips that raise s; later ones do not (the slip screen then decides) [-].
        slip_persist_s: the estimate must stay below the slip line this long to be a slip [s].
        torque_headroom: share of each arm joint's torque limit the squeeze may use [-] (0, 1].
        contact_band: d_0, the squeeze error where the force starts to take over [m] (> 0).
    """

    friction: float = 0.5
    safety_factor: float = 1.5
    initial_force: float = 20.0
    force_rate: float = 200.0
    slip_fraction: float = 0.05
    slip_gain: float = 1.25
    max_slips: int = 3
    slip_persist_s: float = 0.1
    torque_headroom: float = 0.9
    contact_band: float = 0.01

    def __post_init__(self) -> None:
        checks = {"grasp.friction": self.friction > 0, "grasp.safety_factor": self.safety_factor > 1,
                  "grasp.initial_force": self.initial_force >= 0, "grasp.force_rate": self.force_rate > 0,
                  "grasp.slip_fraction": 0 < self.slip_fraction < 1, "grasp.slip_gain": self.slip_gain >= 1,
                  "grasp.max_slips": self.max_slips >= 0, "grasp.slip_persist_s": self.slip_persist_s >= 0,
                  "grasp.torque_headroom": 0 < self.torque_headroom <= 1,
                  "grasp.contact_band": self.contact_band > 0}
        for key, ok in checks.items():
            value = getattr(self, key.split(".")[1])
            if not (math.isfinite(value) and ok):
                raise ParameterError(f"{key}: out of range, got {value!r} (docs/grasp.md)")

    def needed_force(self, mass: float, factor: float | None = None) -> float:
        """N = s·m·g/(2μ) [N] per pad for a held mass ``mass`` [kg] (``factor``: s, default the setting's)."""
        s = self.safety_factor if factor is None else factor
        return s * max(mass, 0.0) * GRAVITY / (2.0 * self.friction)


def squeeze_bound(tau_rest: NDArray[np.float64], direction: NDArray[np.float64],
                  bound: NDArray[np.float64]) -> tuple[float, int]:
    """The largest squeeze N ≥ 0 [N] with |τ_rest + N·b| ≤ bound on every joint [N·m], and the joint
    that sets it (−1: none does).

    ``direction`` is b (the joint torques of a unit squeeze [N·m/N]), ``tau_rest`` the torques
    without it. A joint already past its bound leaves 0; a joint the squeeze barely loads
    (|b| < 1e-9) bounds nothing; +inf if none does.
    """
    loaded = np.abs(direction) >= 1e-9
    with np.errstate(divide="ignore", invalid="ignore"):
        room = np.where(direction > 0, (bound - tau_rest) / direction, (-bound - tau_rest) / direction)
    room = np.where(loaded, room, np.inf)
    joint = int(np.argmin(room))
    if not np.isfinite(room[joint]):
        return math.inf, -1
    return max(0.0, float(room[joint])), joint


def squeeze_capacity(tau_rest: NDArray[np.float64], direction: NDArray[np.float64], limit: NDArray[np.float64],
                     headroom: float) -> float:
    """The largest squeeze N ≥ 0 [N] with |τ_rest + N·b| ≤ headroom·τ_max on every joint [N·m]
    (:func:`squeeze_bound` with the bounds ``headroom·limit``)."""
    return squeeze_bound(tau_rest, direction, headroom * limit)[0]


class GripRule:
    """The squeeze force against time (see the module docstring); one per run.

    Args:
        settings: the rule's parameters.
        dt: control period [s].
    """

    def __init__(self, settings: GripSettings, dt: float) -> None:
        self.settings = settings
        self.dt = dt
        #: the force the rule asks this tick, before the arms' cap [N]
        self.demand = settings.initial_force
        #: the force applied this tick: the demand within the arms' capacity [N]
        self.force = settings.initial_force
        #: what the arms can press at this tick's pose [N]
        self.capacity = math.inf
        #: the largest estimate seen since the grasp closed [kg]
        self.held_mass = 0.0
        #: s in force now (raised by slips) [-]
        self.factor = settings.safety_factor
        #: slips met so far
        self.slips = 0
        self._slipping = False
        self._below = 0  # ticks the estimate has been below the slip line
        self._persist = max(1, int(round(settings.slip_persist_s / dt)))

    def update(self, mass_estimate: float, closed: bool) -> float:
        """Advance one tick with this tick's estimate m̂ [kg]; ``closed``: the pads are blocked on the
        box (the estimate counts only then). Returns the demand [N] (the cap is :meth:`apply`'s)."""
        s = self.settings
        if closed and math.isfinite(mass_estimate):
            if mass_estimate > self.held_mass:
                self.held_mass = mass_estimate
            below = mass_estimate < (1.0 - s.slip_fraction) * self.held_mass and self.held_mass > 0
            self._below = self._below + 1 if below else 0
            slipping = self._below >= self._persist
            if slipping and not self._slipping and self.slips < s.max_slips:  # squeeze harder from now on
                self.factor *= s.slip_gain
                self.slips += 1
            self._slipping = slipping
        wanted = max(s.initial_force, s.needed_force(self.held_mass, self.factor))
        step = s.force_rate * self.dt
        self.demand = min(wanted, self.demand + step) if wanted > self.demand else wanted
        return self.demand

    def apply(self, capacity: float) -> float:
        """This tick's force [N]: the demand within ``capacity`` [N] (:func:`squeeze_capacity`)."""
        self.capacity = capacity
        self.force = min(self.demand, capacity)
        return self.force
