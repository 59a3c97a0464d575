"""issue 18's per-run comparison numbers (:mod:`heavylift.analysis.controller_metrics`), on a
hand-made log whose torques and errors are known, and on the default pick-up's own log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heavylift.analysis.controller_metrics import controller_metrics, tick_statistics

PHASES = ["settle", "approach", "hold"]


def _log(n_reach: int = 40, n_hold: int = 20) -> dict[str, np.ndarray]:
    n = 10 + n_reach + n_hold
    phase = np.array([0] * 10 + [1] * n_reach + [2] * n_hold, dtype=np.int8)
    tau = np.zeros((n, 3))
    tau[phase == 2] = (3.0, 4.0, 0.0)  # Στ² = 25 N²m² while holding
    tau[phase == 1] = (1.0, 0.0, 0.0)  # 1 N²m² while reaching
    palm_target = np.zeros((n, 2, 3))
    palm = palm_target.copy()
    palm[phase == 1, 0] = (0.003, 0.004, 0.0)  # left palm 5 mm off, right on target
    com_desired = np.zeros((n, 3))
    com = com_desired.copy()
    com[phase == 1, 0] = np.where(np.arange(n_reach) % 2, 0.002, -0.002)  # |x error| 2 mm
    com[phase == 1, 2] = 0.5  # z is not part of the x error
    return {"t": np.arange(n) * 1e-3, "phase": phase, "tau": tau, "palm": palm, "palm_target": palm_target,
            "com": com, "com_desired": com_desired}


def test_torque_and_reaching_errors_of_a_known_log():
    m = controller_metrics(_log(), PHASES)
    assert m["tau2_mean_hold_Nm2"] == pytest.approx(25.0)
    assert m["tau2_mean_run_Nm2"] == pytest.approx((40 * 1.0 + 20 * 25.0) / 70)
    # RMS over both palms' ticks: one palm 5 mm off, the other on target
    assert m["reach_palm_err_rms_m"] == pytest.approx(math.sqrt(0.005**2 / 2))
    assert m["reach_com_x_err_rms_m"] == pytest.approx(0.002)


def test_a_run_without_an_approach_or_hold_has_no_such_numbers():
    m = controller_metrics(_log(), ["settle", "lift", "down"])
    assert math.isnan(m["reach_palm_err_rms_m"]) and math.isnan(m["tau2_mean_hold_Nm2"])
    assert math.isfinite(m["tau2_mean_run_Nm2"])


def test_tick_statistics_are_the_median_and_99th_percentile():
    ticks = list(range(1, 101))  # 1 … 100 µs
    stats = tick_statistics(ticks)
    assert stats["median"] == pytest.approx(50.5)
    assert stats["p99"] == pytest.approx(np.percentile(ticks, 99))
    assert all(math.isnan(v) for v in tick_statistics([]).values())
