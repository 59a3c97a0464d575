"""First-order lag 1/(τs + 1), discretised exactly at the control period (eq. 6).

The paper smooths the robot CoM reference with it, so that a jump of the mass estimate does
not become a step of the CoM command (which would throw the ZMP off the plate, eq. 5).
"""

from __future__ import annotations

import math

from heavylift.core.checks import require_finite, require_non_negative, require_positive
from heavylift.exceptions import ParameterError

__all__ = ["FirstOrderLag"]


class FirstOrderLag:
    """Discrete first-order lag, exact for an input held constant over each period.

    Zero-order-hold discretisation of 1/(τs + 1) (eq. 6), with a = exp(−dt/τ):

        y_{k+1} = a · y_k + (1 − a) · u_k

    Timing: ``y_k`` is the continuous output at t = k·dt, and ``u_k`` is held over
    [k·dt, (k+1)·dt). The value ``step(u_k)`` returns is y_{k+1}, the output at the *end* of the
    tick. So the n-th call of ``step`` returns y(n·dt), and for a unit step from rest the n-th
    call returns exactly 1 − exp(−n·dt/τ), the continuous step response at that sample.

    ``tau = 0`` makes the lag a pass-through: ``step(u)`` returns ``u``.

    Args:
        tau: Time constant τ [s]; >= 0 and finite.
        dt: Sample period [s]; > 0 and finite.
        initial: Output at k = 0, in the unit of the filtered signal.
    """

    __slots__ = ("_tau", "_dt", "_gain", "_initial", "_value")

    def __init__(self, tau: float, dt: float, initial: float = 0.0) -> None:
        require_non_negative("tau", tau)
        require_positive("dt", dt)
        require_finite("initial", initial)
        self._tau = float(tau)
        self._dt = float(dt)
        # 1 − a via expm1: for τ ≫ dt, 1 − exp(−dt/τ) would lose digits to cancellation.
        self._gain = 1.0 if tau == 0.0 else -math.expm1(-dt / tau)
        self._initial = float(initial)
        self._value = self._initial

    @classmethod
    def from_cutoff(cls, cutoff_hz: float, dt: float, initial: float = 0.0) -> FirstOrderLag:
        """The lag whose −3 dB frequency is ``cutoff_hz`` [Hz]: τ = 1/(2π·cutoff) [s]."""
        require_positive("cutoff_hz", cutoff_hz)
        return cls(1.0 / (2.0 * math.pi * cutoff_hz), dt, initial)

    @property
    def tau(self) -> float:
        """Time constant τ [s]."""
        return self._tau

    @property
    def dt(self) -> float:
        """Sample period [s]."""
        return self._dt

    @property
    def value(self) -> float:
        """The current output y_k (the value the last ``step`` returned)."""
        return self._value

    def step(self, u: float) -> float:
        """Advance one period with input ``u`` held over it; return the new output y_{k+1}."""
        if self._tau == 0.0:
            # Exact pass-through; y + (u − y) can differ from u in the last bits.
            self._value = float(u)
        else:
            # Update form y + (1 − a)(u − y): the same recursion as a·y + (1 − a)·u, but a
            # constant input is then approached without round-off drift.
            self._value += self._gain * (float(u) - self._value)
        return self._value

    def reset(self, value: float | None = None) -> None:
        """Restart the filter at ``value`` (default: the ``initial`` given at construction)."""
        if value is None:
            self._value = self._initial
            return
        if not math.isfinite(value):
            raise ParameterError(f"value must be finite, got {value}")
        self._value = float(value)

    def __repr__(self) -> str:
        return f"FirstOrderLag(tau={self._tau}, dt={self._dt}, value={self._value})"
