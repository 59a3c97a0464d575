"""Estimate of the held object's mass from the base force/torque sensor (paper, Sec. 3.2).

Whatever the robot holds loads the base sensor beyond the robot's own weight, so
m̃_obj = lowpass((F_z − bias − m_rob·g) / g), clipped at >= 0 and starting at 0 (docs/design.md, "The mass estimate").
"""

from __future__ import annotations


import numpy as np
from numpy.typing import ArrayLike

from heavylift.core.smoothing import FirstOrderLag
from heavylift.core.checks import require_non_negative, require_positive
from heavylift.exceptions import ParameterError

__all__ = ["MassEstimator"]


class MassEstimator:
    """Low-pass mass estimate of the held object, updated once per control tick.

    The low-pass is a first-order lag with time constant 1/(2π·cutoff) [s], discretised
    exactly at ``dt`` (:class:`~heavylift.core.smoothing.FirstOrderLag`), starting at 0.

    Only the *output* is clipped at 0, not the filter state: clipping the state would
    rectify the noise of an empty-handed reading and bias the estimate upward.

    A safety monitor may :meth:`freeze` the estimate (e.g. when the sensor reading is
    implausible); while frozen, :meth:`update` returns the last good estimate and does not
    advance the filter.

    Args:
        robot_mass: Mass carried by the sensor when nothing is held, m_rob [kg]; >= 0.
        cutoff_hz: −3 dB frequency of the low-pass [Hz]; > 0.
        dt: Update period [s]; > 0.
        g: Gravity acceleration [m/s²]; > 0.
    """

    __slots__ = ("_robot_mass", "_g", "_robot_weight", "_bias", "_filter", "_frozen", "_estimate")

    def __init__(
        self, robot_mass: float, cutoff_hz: float = 2.0, dt: float = 0.001, g: float = 9.81
    ) -> None:
        require_non_negative("robot_mass", robot_mass)
        require_positive("g", g)
        self._filter = FirstOrderLag.from_cutoff(cutoff_hz, dt, initial=0.0)
        self._robot_mass = float(robot_mass)
        self._g = float(g)
        self._robot_weight = self._robot_mass * self._g
        self._bias = 0.0
        self._frozen = False
        self._estimate = 0.0

    @property
    def robot_mass(self) -> float:
        """m_rob [kg]."""
        return self._robot_mass

    @property
    def tau(self) -> float:
        """Time constant of the low-pass, 1/(2π·cutoff) [s]."""
        return self._filter.tau

    @property
    def bias(self) -> float:
        """Sensor F_z offset removed from every reading [N] (0 until :meth:`tare`)."""
        return self._bias

    @property
    def estimate(self) -> float:
        """Current object-mass estimate m̃_obj [kg], >= 0."""
        return self._estimate

    @property
    def frozen(self) -> bool:
        """Whether :meth:`update` is currently holding the estimate."""
        return self._frozen

    def tare(self, fz_samples: ArrayLike) -> float:
        """Capture the sensor bias from F_z readings [N] taken while nothing is held.

        bias = mean(F_z) − m_rob·g [N]. The filter restarts at 0, since what it had
        accumulated was measured against the old bias.

        Returns:
            The new bias [N].
        """
        samples = np.asarray(fz_samples, dtype=float).ravel()
        if samples.size == 0:
            raise ParameterError("fz_samples must hold at least one reading, got none")
        if not np.all(np.isfinite(samples)):
            raise ParameterError("fz_samples must be finite")
        self._bias = float(np.mean(samples)) - self._robot_weight
        self._filter.reset(0.0)
        self._estimate = 0.0
        return self._bias

    def update(self, f_z: float) -> float:
        """Feed one vertical force reading F_z [N] (plate on robot, up positive).

        Returns:
            The new estimate m̃_obj [kg]; while frozen, the held one.
        """
        if self._frozen:
            return self._estimate
        raw_mass = (f_z - self._bias - self._robot_weight) / self._g
        filtered = self._filter.step(raw_mass)
        self._estimate = filtered if filtered > 0.0 else 0.0
        return self._estimate

    def freeze(self, value: float | None = None) -> None:
        """Hold the estimate until :meth:`unfreeze`: at its current value, or at ``value`` [kg].

        A safety monitor that recognises a bad sensor stream only some ticks after it began
        (a stuck reading) passes the estimate it had before, its last good value.
        """
        if value is not None:
            require_non_negative("a frozen mass estimate", value)
            self._estimate = float(value)
        self._frozen = True

    def unfreeze(self) -> None:
        """Resume filtering from the held state."""
        self._frozen = False

    def reset(self) -> None:
        """Back to the start of a lift: estimate and filter at 0, not frozen; the bias stays."""
        self._filter.reset(0.0)
        self._estimate = 0.0
        self._frozen = False

    def __repr__(self) -> str:
        return (
            f"MassEstimator(robot_mass={self._robot_mass}, tau={self.tau}, "
            f"bias={self._bias}, estimate={self._estimate}, frozen={self._frozen})"
        )
