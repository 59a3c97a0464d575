"""The first-order lag (eq. 6) against the continuous solution of 1/(τs + 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from heavylift.exceptions import ParameterError
from heavylift.core.smoothing import FirstOrderLag


def test_reaches_63_percent_of_a_step_at_one_time_constant() -> None:
    lag = FirstOrderLag(tau=0.1, dt=0.001)
    for _ in range(100):  # t = 100 · 1 ms = τ
        lag.step(1.0)
    assert lag.value == pytest.approx(1.0 - math.exp(-1.0), abs=1e-9)
    assert lag.value == pytest.approx(0.632, abs=5e-4)


@pytest.mark.parametrize(("tau", "dt"), [(0.1, 0.001), (0.35, 0.001), (0.02, 0.0025), (5.0, 0.001)])
def test_equals_the_continuous_step_response_at_every_sample(tau: float, dt: float) -> None:
    lag = FirstOrderLag(tau=tau, dt=dt)
    n = int(round(8.0 * tau / dt))
    outputs = np.array([lag.step(1.0) for _ in range(n)])
    # The k-th call (k = 1..n) returns the output at t = k·dt.
    t = dt * np.arange(1, n + 1)
    np.testing.assert_allclose(outputs, -np.expm1(-t / tau), rtol=0.0, atol=1e-12)


def test_step_of_arbitrary_height_from_a_non_zero_start() -> None:
    tau, dt, y0, u = 0.05, 0.001, -0.3, 0.7
    lag = FirstOrderLag(tau=tau, dt=dt, initial=y0)
    outputs = np.array([lag.step(u) for _ in range(300)])
    t = dt * np.arange(1, 301)
    np.testing.assert_allclose(outputs, u + (y0 - u) * np.exp(-t / tau), rtol=0.0, atol=1e-12)


def test_zero_order_hold_is_exact_for_a_staircase_input() -> None:
    # Hold 1 for 30 ticks, then 0: after the switch the output decays from y(30·dt).
    tau, dt = 0.02, 0.001
    lag = FirstOrderLag(tau=tau, dt=dt)
    for _ in range(30):
        lag.step(1.0)
    peak = 1.0 - math.exp(-30 * dt / tau)
    for _ in range(40):
        lag.step(0.0)
    assert lag.value == pytest.approx(peak * math.exp(-40 * dt / tau), abs=1e-12)


def test_value_is_the_last_returned_output() -> None:
    lag = FirstOrderLag(tau=0.1, dt=0.001, initial=0.2)
    assert lag.value == 0.2
    returned = lag.step(1.0)
    assert lag.value == returned
    assert returned == pytest.approx(0.2 + 0.8 * (1.0 - math.exp(-0.01)), abs=1e-15)


def test_reset_restarts_the_response() -> None:
    lag = FirstOrderLag(tau=0.1, dt=0.001, initial=0.5)
    first = [lag.step(2.0) for _ in range(50)]
    lag.reset()
    assert lag.value == 0.5
    assert [lag.step(2.0) for _ in range(50)] == first
    lag.reset(-1.0)
    assert lag.value == -1.0
    assert lag.step(-1.0) == -1.0


def test_tau_zero_passes_through() -> None:
    lag = FirstOrderLag(tau=0.0, dt=0.001, initial=3.0)
    for u in (1.0, -2.5, 1e20, 1.0, 0.1):
        assert lag.step(u) == u
        assert lag.value == u


@given(st.floats(min_value=1e-4, max_value=10.0), st.floats(min_value=1e-5, max_value=0.1))
def test_output_moves_toward_the_input_without_overshoot(tau: float, dt: float) -> None:
    lag = FirstOrderLag(tau=tau, dt=dt)
    previous = lag.value
    for _ in range(20):
        y = lag.step(1.0)
        assert previous <= y <= 1.0
        previous = y


def test_from_cutoff_sets_tau() -> None:
    tau = FirstOrderLag.from_cutoff(2.0, 0.001).tau
    assert tau == pytest.approx(1.0 / (4.0 * math.pi), rel=1e-15)


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"tau": -0.1, "dt": 0.001}, r"^tau must be >= 0, got -0\.1$"),
        ({"tau": math.nan, "dt": 0.001}, r"^tau must be >= 0, got nan$"),
        ({"tau": math.inf, "dt": 0.001}, r"^tau must be finite"),
        ({"tau": 0.1, "dt": 0.0}, r"^dt must be > 0, got 0\.0$"),
        ({"tau": 0.1, "dt": -0.001}, r"^dt must be > 0"),
        ({"tau": 0.1, "dt": 0.001, "initial": math.nan}, r"^initial must be finite"),
    ],
)
def test_invalid_parameters_raise(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        FirstOrderLag(**kwargs)


def test_invalid_cutoff_raises_naming_it() -> None:
    with pytest.raises(ParameterError, match=r"^cutoff_hz must be > 0, got -2\.0$"):
        FirstOrderLag.from_cutoff(-2.0, 0.001)
