"""Consumed torque, the paper's Fig. 5 measure: Σ_i τ_i² over the commanded joint torques [N²·m²].

The one place it is computed: the circle metrics and plots, the sweeps' and the tuner's tables.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray


def consumed_torque_per_tick(tau: NDArray[Any]) -> NDArray[np.float64]:
    """Σ_i τ_i² of every tick of ``tau`` (ticks × joints, [N·m]) [N²·m²]."""
    tau = np.asarray(tau, dtype=float)
    return (tau * tau).sum(axis=1)


def consumed_torque(tau: NDArray[Any]) -> float:
    """Mean over the ticks of Σ_i τ_i² [N²·m²] (NaN for no tick)."""
    return float(np.mean(consumed_torque_per_tick(tau))) if len(tau) else math.nan
