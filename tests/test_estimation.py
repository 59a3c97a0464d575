"""The object-mass estimate from the base F/T sensor's F_z."""

from __future__ import annotations

import math

import numpy as np
import pytest

from heavylift.core.estimation.mass import MassEstimator
from heavylift.exceptions import ParameterError

M_ROB = 52.0
G = 9.81
DT = 0.001
ROBOT_WEIGHT = M_ROB * G


def run(estimator: MassEstimator, f_z: float, ticks: int) -> list[float]:
    return [estimator.update(f_z) for _ in range(ticks)]


def test_starts_at_zero() -> None:
    estimator = MassEstimator(M_ROB)
    assert estimator.estimate == 0.0
    assert estimator.update(ROBOT_WEIGHT) == 0.0


def test_step_reaches_63_percent_at_one_time_constant() -> None:
    # A cut-off for which τ = 80 ms lies on a sample.
    tau = 0.080
    estimator = MassEstimator(M_ROB, cutoff_hz=1.0 / (2.0 * math.pi * tau), dt=DT)
    assert estimator.tau == pytest.approx(tau, rel=1e-14)
    run(estimator, ROBOT_WEIGHT + 20.0 * G, 80)
    assert estimator.estimate == pytest.approx(20.0 * (1.0 - math.exp(-1.0)), abs=1e-9)


def test_step_at_the_default_cutoff() -> None:
    estimator = MassEstimator(M_ROB, cutoff_hz=2.0, dt=DT)
    tau = 1.0 / (2.0 * math.pi * 2.0)
    assert estimator.tau == pytest.approx(tau, rel=1e-15)
    history = np.array(run(estimator, ROBOT_WEIGHT + 20.0 * G, 1000))
    t = DT * np.arange(1, history.size + 1)
    np.testing.assert_allclose(history, 20.0 * -np.expm1(-t / tau), rtol=0.0, atol=1e-10)
    # 63.2 % is crossed between the two samples around t = τ (79.6 ms).
    assert history[78] < 20.0 * (1.0 - math.exp(-1.0)) < history[79]
    # At 5 τ a first-order lag is still e^−5 = 0.67 % short; it is within 0.5 % from
    # ln(200)·τ ≈ 5.3 τ on.
    at_5_tau = float(np.interp(5.0 * tau, t, history))
    assert 1.0 - at_5_tau / 20.0 == pytest.approx(math.exp(-5.0), rel=1e-3)
    settled = history[t >= math.log(200.0) * tau]
    assert np.all(np.abs(settled - 20.0) <= 0.005 * 20.0)


def test_white_force_noise_is_rejected() -> None:
    rng = np.random.default_rng(20150101)
    estimator = MassEstimator(M_ROB, cutoff_hz=2.0, dt=DT)
    f_z = ROBOT_WEIGHT + 20.0 * G + rng.normal(0.0, 5.0, size=31_000)
    history = np.array([estimator.update(float(f)) for f in f_z])
    settled = history[1000:]  # after 12 τ
    # Raw noise is 5/9.81 = 0.51 kg; a 2 Hz lag at 1 kHz passes sqrt((1 − a)/(1 + a)) ≈ 8 %.
    assert np.std(settled) < 0.05
    assert np.mean(settled) == pytest.approx(20.0, abs=0.02)


def test_tare_removes_a_constant_bias() -> None:
    bias = 7.3  # [N]
    rng = np.random.default_rng(7)
    estimator = MassEstimator(M_ROB)
    # Before taring, the bias reads as 0.74 kg of object.
    run(estimator, ROBOT_WEIGHT + bias, 2000)
    assert estimator.estimate == pytest.approx(bias / G, abs=1e-6)
    empty_handed = ROBOT_WEIGHT + bias + rng.normal(0.0, 0.01, size=500)
    assert estimator.tare(empty_handed) == pytest.approx(bias, abs=0.002)
    assert estimator.estimate == 0.0  # taring restarts the filter
    run(estimator, ROBOT_WEIGHT + bias, 2000)
    assert estimator.estimate == pytest.approx(0.0, abs=2e-4)
    run(estimator, ROBOT_WEIGHT + bias + 20.0 * G, 2000)
    assert estimator.estimate == pytest.approx(20.0, abs=2e-4)


def test_tare_rejects_empty_samples() -> None:
    with pytest.raises(ParameterError, match="fz_samples"):
        MassEstimator(M_ROB).tare([])


def test_lighter_than_robot_readings_clip_at_zero() -> None:
    estimator = MassEstimator(M_ROB)
    assert all(value == 0.0 for value in run(estimator, ROBOT_WEIGHT - 50.0, 500))
    # The filter state is not clipped, so after a negative excursion the estimate lags behind
    # a true step rather than jumping: it comes back from below zero.
    first = estimator.update(ROBOT_WEIGHT + 20.0 * G)
    assert first == 0.0


def test_freeze_holds_the_estimate_and_unfreeze_resumes() -> None:
    estimator = MassEstimator(M_ROB)
    run(estimator, ROBOT_WEIGHT + 20.0 * G, 3000)
    held = estimator.estimate
    estimator.freeze()
    assert estimator.frozen
    assert all(value == held for value in run(estimator, ROBOT_WEIGHT, 1000))
    assert estimator.estimate == held
    estimator.unfreeze()
    # The filter resumes exactly where it stopped: one step of the lag from `held` toward 0.
    gain = -math.expm1(-DT / estimator.tau)
    assert estimator.update(ROBOT_WEIGHT) == pytest.approx(held * (1.0 - gain), abs=1e-12)


def test_reset_clears_estimate_and_freeze_but_keeps_bias() -> None:
    estimator = MassEstimator(M_ROB)
    estimator.tare([ROBOT_WEIGHT + 3.0])
    run(estimator, ROBOT_WEIGHT + 3.0 + 10.0 * G, 500)
    estimator.freeze()
    estimator.reset()
    assert estimator.estimate == 0.0 and not estimator.frozen
    assert estimator.bias == pytest.approx(3.0, abs=1e-12)
    assert estimator.update(ROBOT_WEIGHT + 3.0) == 0.0


def test_update_returns_a_plain_float() -> None:
    assert type(MassEstimator(M_ROB).update(ROBOT_WEIGHT + 100.0)) is float


@pytest.mark.parametrize(
    ("kwargs", "message"),
    [
        ({"robot_mass": -1.0}, r"^robot_mass must be >= 0"),
        ({"robot_mass": 52.0, "cutoff_hz": 0.0}, r"^cutoff_hz must be > 0, got 0\.0$"),
        ({"robot_mass": 52.0, "dt": -0.001}, r"^dt must be > 0, got -0\.001$"),
        ({"robot_mass": 52.0, "g": 0.0}, r"^g must be > 0"),
    ],
)
def test_invalid_parameters_raise(kwargs: dict[str, float], message: str) -> None:
    with pytest.raises(ParameterError, match=message):
        MassEstimator(**kwargs)
