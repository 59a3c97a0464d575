"""The real-time pacer's bookkeeping (heavylift.sim.realtime) on a fake clock: no timing is asserted,
only what the pacer counts and reports for ticks whose durations the test chooses."""

from __future__ import annotations

import pytest

from heavylift.sim.realtime import DeadlineStats, WallClockPacer

PERIOD = 1e-3


class FakeClock:
    """A clock that moves only when the 'work' or the pacer's sleep moves it [s]."""

    def __init__(self) -> None:
        self.now = 100.0
        self.slept: list[float] = []

    def __call__(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        assert seconds > 0
        self.slept.append(seconds)
        self.now += seconds


def run_ticks(work_s: list[float]) -> tuple[WallClockPacer, FakeClock]:
    clock = FakeClock()
    pacer = WallClockPacer(PERIOD, clock=clock, sleep=clock.sleep)
    pacer.start()
    for w in work_s:
        clock.now += w
        pacer.tick_done()
    return pacer, clock


def test_ticks_within_the_period_miss_nothing_and_keep_the_grid() -> None:
    pacer, clock = run_ticks([0.3e-3] * 10)
    s = pacer.stats.summary()
    assert s["ticks"] == 10 and s["missed_deadlines"] == 0 and s["resyncs"] == 0
    assert s["tick_latency_us"]["p50"] == pytest.approx(300.0)
    # each sleep fills the rest of the period: the loop ends exactly on the 1 kHz grid
    assert clock.slept == pytest.approx([0.7e-3] * 10)
    assert clock.now - 100.0 == pytest.approx(10 * PERIOD)


def test_a_late_tick_is_one_miss_and_the_next_catches_up_on_the_grid() -> None:
    pacer, clock = run_ticks([0.2e-3, 1.5e-3, 0.2e-3, 0.2e-3])
    s = pacer.stats.summary()
    assert s["missed_deadlines"] == 1
    assert s["worst_overrun_us"] == pytest.approx(500.0)  # tick 1 was due by 2 ms, ended at 2.5 ms
    # tick 2 starts at once (no sleep after the late tick), 0.5 ms after it was due, and ends at
    # 2.7 ms, within its deadline of 3 ms; tick 3 is back on the grid
    assert s["wake_lateness_us"]["max"] == pytest.approx(500.0)
    assert len(clock.slept) == 3
    assert clock.now - 100.0 == pytest.approx(4 * PERIOD)
    assert s["tick_latency_us"]["max"] == pytest.approx(1500.0)


def test_a_tick_a_whole_period_behind_resyncs_instead_of_bursting() -> None:
    pacer, clock = run_ticks([0.2e-3, 3.5e-3, 0.2e-3])
    s = pacer.stats.summary()
    assert s["resyncs"] == 1 and s["missed_deadlines"] == 1
    # re-anchored at the late tick's end: the next tick is due then and not counted late
    assert s["wake_lateness_us"]["max"] == pytest.approx(0.0, abs=1e-6)
    assert clock.now - 100.0 == pytest.approx(1e-3 + 3.5e-3 + 1e-3)


def test_percentiles_and_fraction_from_recorded_latencies() -> None:
    stats = DeadlineStats(PERIOD)
    for i in range(100):  # latencies 0, 10, …, 990 µs, the last ten past a 0.9 ms deadline
        stats.record(0.0, i * 10e-6, 0.9e-3 + 1e-9, 0.0)
    s = stats.summary()
    assert s["ticks"] == 100 and s["missed_deadlines"] == 9
    assert s["missed_fraction"] == pytest.approx(0.09)
    assert s["tick_latency_us"]["p50"] == pytest.approx(495.0)
    assert s["tick_latency_us"]["max"] == pytest.approx(990.0)
    assert s["rate_hz"] == pytest.approx(1000.0)


def test_empty_summary_and_bad_period() -> None:
    s = DeadlineStats(PERIOD).summary()
    assert s["ticks"] == 0 and s["tick_latency_us"]["p50"] is None
    with pytest.raises(ValueError, match="period_s"):
        DeadlineStats(0.0)
    with pytest.raises(RuntimeError, match="start"):
        WallClockPacer(PERIOD).tick_done()
