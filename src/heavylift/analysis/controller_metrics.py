"""What a controller comparison reads off one run (issue 18): torque, tracking and the tick's cost.

For every run, not only circles (whose turns :func:`heavylift.analysis.metrics.circle_metrics`
covers): the mean consumed torque Σ_i τ_i² over the whole run and over the ``hold`` phase
[N²·m²] (Fig. 5's measure, :mod:`heavylift.analysis.torque`), the palms' and the CoM's tracking
errors while reaching (the ``approach`` phase, free motion: the palm error the 3D distance of
the plant's palm from its target over both hands, the CoM error the x distance of the robot's CoM
from the eq. 6–7 reference) [m], and the controller tick, the wall time of each
``controller.step`` call of the run, median and 99th percentile [µs].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.analysis.torque import consumed_torque_per_tick

__all__ = ["controller_metrics", "mean_or_nan", "tick_statistics"]


def _phase_mask(log: Mapping[str, NDArray[Any]], phases: Sequence[str], name: str) -> NDArray[np.bool_]:
    """The ticks logged in phase ``name`` (none if the run has no such phase)."""
    if name not in phases:
        return np.zeros(len(log["t"]), dtype=bool)
    return np.asarray(log["phase"] == phases.index(name))


def mean_or_nan(values: NDArray[np.float64]) -> float:
    """The mean of ``values``, NaN for none."""
    return float(np.mean(values)) if values.size else math.nan


def _rms(values: NDArray[np.float64]) -> float:
    return float(np.sqrt(np.mean(values**2))) if values.size else math.nan


def controller_metrics(log: Mapping[str, NDArray[Any]], phases: Sequence[str]) -> dict[str, float]:
    """``tau2_mean_run_Nm2``, ``tau2_mean_hold_Nm2`` [N²·m²], ``reach_palm_err_rms_m`` and
    ``reach_com_x_err_rms_m`` [m] of a run's log (NaN where the run has no such ticks)."""
    tau2 = consumed_torque_per_tick(np.asarray(log["tau"], dtype=float))
    reach = _phase_mask(log, phases, "approach")
    palm_err = np.linalg.norm(np.asarray(log["palm"][reach], dtype=float)
                              - np.asarray(log["palm_target"][reach], dtype=float), axis=2)
    com_x_err = (np.asarray(log["com_desired"][reach, 0], dtype=float)
                 - np.asarray(log["com"][reach, 0], dtype=float))
    return {
        "tau2_mean_run_Nm2": mean_or_nan(tau2),
        "tau2_mean_hold_Nm2": mean_or_nan(tau2[_phase_mask(log, phases, "hold")]),
        "reach_palm_err_rms_m": _rms(palm_err),
        "reach_com_x_err_rms_m": _rms(com_x_err),
    }


def tick_statistics(durations_us: Sequence[float]) -> dict[str, float]:
    """Median and 99th percentile of per-tick durations [µs] (NaN for none)."""
    times = np.asarray(durations_us, dtype=float)
    if not times.size:
        return {"median": math.nan, "p99": math.nan}
    return {"median": float(np.median(times)), "p99": float(np.percentile(times, 99))}
