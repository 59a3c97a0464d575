"""The figures of issue 19 from a small synthetic log (heavylift.reports.load_plots)."""

import numpy as np

from heavylift.scenario.load import load_scenario
from heavylift.reports.load_plots import has_load_channels, write_load_figures


def _log(n=300):
    t = np.arange(n) * 1e-3
    held = np.clip((t - 0.1) / 0.1, 0, 1)
    mid = np.stack([np.full(n, 0.6), np.zeros(n), np.full(n, 0.2)], axis=1)
    return {
        "t": t,
        "phase": np.zeros(n, dtype="i1"),
        "phases": np.array(["lift"]),
        "mass_estimate": (20 * held).astype("f4"),
        "load_mass_estimate": (20 * held).astype("f4"),
        "load_com_estimate": np.tile([0.6, 0.08], (n, 1)).astype("f4"),
        "palm_model": np.stack([mid + [0, 0.15, 0], mid - [0, 0.15, 0]], axis=1).astype("f4"),
        "object_pos": (mid + np.outer(held, [0, 0, 0.05])).astype("f4"),
        "object_quat": np.tile([1.0, 0, 0, 0], (n, 1)).astype("f4"),
        "zmp_ft": np.stack([0.1 * held, 0.02 * held], axis=1).astype("f4"),
        "zmp_contact": np.stack([0.08 * held, 0.015 * held], axis=1).astype("f4"),
        "palm_force_z": np.stack([150 * held, 46 * held], axis=1).astype("f4"),
    }


def test_three_figures_for_a_log_with_the_load_channels(tmp_path):
    config = load_scenario("pickup_offset")
    written = write_load_figures(tmp_path, _log(), config)
    assert [p.name for p in written] == ["load_estimate.png", "zmp_top_view.png", "palm_forces.png"]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and path.stat().st_size > 10_000


def test_no_figures_without_the_load_channels(tmp_path):
    log = _log()
    del log["load_com_estimate"]
    assert not has_load_channels(log)
    assert write_load_figures(tmp_path, log, load_scenario("pickup_offset")) == []
    assert list(tmp_path.iterdir()) == []
