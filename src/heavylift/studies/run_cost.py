"""The fixed cost of one closed-loop run: what a sweep worker pays besides the simulated ticks.

Measured in a fresh ``spawn``ed process (as a sweep worker starts), for one scenario:

* ``import_s``: importing what a worker needs (NumPy, MuJoCo, heavylift's sim and analysis) —
  paid once per worker, which the sweep's pool keeps for all its runs;
* per run: ``load_scenario_s`` (YAML to a resolved config), ``scene_compile_ms`` and
  ``model_copy_ms`` (``MjModel`` from the scene XML, against copying an already compiled one: a
  cache of compiled models can gain at most their difference, since every run mutates its model —
  the friction's per-tick ``frictionloss``, the controller's mass error — and must get its own),
  ``setup_s`` (everything :func:`heavylift.sim.runner.run_scenario` does outside its loop: scene,
  controller, plant settling), ``loop_s`` (the ticks), ``summary_s``;
* ``folder_no_plots_s`` and ``folder_plots_s``: writing the run folder without and with its
  figures, which ``heavylift run`` does and a sweep worker does not (it returns its summary row).

``heavylift bench --sweep`` reports it beside the runs per minute (:mod:`heavylift.studies.throughput`).
"""

from __future__ import annotations

import multiprocessing
import tempfile
import time
from pathlib import Path
from typing import Any


def _measure(scenario: str) -> dict[str, Any]:
    start = time.perf_counter()
    import copy

    import mujoco

    from heavylift.analysis.metrics import summarize
    from heavylift.scenario.load import load_scenario
    from heavylift.sim.factories import scene_spec
    from heavylift.sim.runner import run_scenario
    from heavylift.sim.scene import scene_xml
    from heavylift.studies.runs import write_run

    imported = time.perf_counter()
    config = load_scenario(scenario)
    loaded = time.perf_counter()
    xml = scene_xml(scene_spec(config))
    a = time.perf_counter()
    model = mujoco.MjModel.from_xml_string(xml)
    b = time.perf_counter()
    copy.copy(model)
    c = time.perf_counter()
    result = run_scenario(config)
    ran = time.perf_counter()
    summarize(result)
    summarized = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        write_run(result, Path(tmp) / "bare", plots=False)
        bare = time.perf_counter()
        write_run(result, Path(tmp) / "plots", plots=True)
        plots = time.perf_counter()
    return {"scenario": scenario, "import_s": imported - start, "load_scenario_s": loaded - imported,
            "scene_compile_ms": 1e3 * (b - a), "model_copy_ms": 1e3 * (c - b),
            "setup_s": (ran - c) - result.wall_time_s, "loop_s": result.wall_time_s,
            "summary_s": summarized - ran, "folder_no_plots_s": bare - summarized, "folder_plots_s": plots - bare}


def fixed_costs(scenario: str = "pickup") -> dict[str, Any]:
    """One run of ``scenario`` in a fresh worker process, timed by stage (see the module docstring)."""
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        report: dict[str, Any] = pool.apply(_measure, (scenario,))
    per_run = report["load_scenario_s"] + report["setup_s"] + report["summary_s"]
    report["sweep_fixed_per_run_s"] = per_run
    report["sweep_fixed_share"] = per_run / (per_run + report["loop_s"])
    report["plots_share_of_a_run_folder"] = report["folder_plots_s"] / (
        report["folder_plots_s"] + report["loop_s"] + per_run)
    return report
