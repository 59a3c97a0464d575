"""Sweeps: many closed-loop runs over scenario keys, on local worker processes or a Ray cluster.

A sweep spec is YAML data::

    scenario: pickup               # a shipped scenario name, or a path (relative to the spec)
    base: {planner.tau: 0.3}       # optional: fixed overrides, as with ``--set``
    grid:                          # either the product of lists ...
      object.mass: [10, 20, 30]
      planner.kind: [bpb, bp]
    random:                        # ... or n uniform draws (numbers: [lo, hi]; others: choices)
      n: 50
      seed: 1
      ranges: {object.mass: [5, 30], planner.kind: [bpb, bp]}

:func:`load_sweep` checks all of it, and resolves every point through
:func:`heavylift.scenario.load.load_scenario`, before any run starts: a bad key or value is one line
naming the spec file and the key. A point is identified by a hash of its resolved overrides
(:func:`point_id`), so a sweep killed at any moment and restarted with ``resume=True`` runs
each missing point once and never repeats a finished one.

Results go to one CSV table, one row per point (its swept keys, then its summary), appended and
flushed as each point finishes, then sorted into spec order when the sweep completes, and then
written again with typed columns as ``results.parquet`` (:mod:`heavylift.io.results_table`): both
are pure functions of the spec (the same on every backend). Wall times, which are not, go to a
separate ``timings.csv``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from heavylift.scenario.schema import Scenario
from heavylift.studies.append_table import CLOCK_STATS_KEYS
from heavylift.io.outputs import check_output_dir, claimed
from heavylift.studies.executor import TIMING_KEYS, Backend, Job, ProcessBackend, prepare_out_dir, run_jobs
from heavylift.studies.sweep_spec import Sweep


def run_config(config: Scenario) -> tuple[dict[str, Any], dict[str, Any]]:
    """One closed-loop run of a resolved config: (its summary, its timings).

    The summary is :func:`heavylift.analysis.metrics.summarize` plus ``torque_sq_mean`` [N²·m²], less
    the wall-clock entries, which are returned apart because they differ from machine to machine,
    and the per-tick clock statistics (controller tick, QP solve time), which are dropped.
    """
    from heavylift.analysis.metrics import summarize
    from heavylift.sim.runner import run_scenario

    result = run_scenario(config)
    summary = summarize(result).to_dict()  # a row of the table: the summary's keys, then one more
    summary["torque_sq_mean"] = summary["tau2_mean_run_Nm2"]  # the same mean Στ² over the run, kept by name
    timings = {key: summary.pop(key) for key in TIMING_KEYS if key in summary}
    for key in CLOCK_STATS_KEYS:
        summary.pop(key, None)
    return summary, timings


def _spec_text(sweep: Sweep) -> str:
    """The sweep's spec file as written, or (a sweep built in code) its points' overrides in YAML."""
    try:
        return Path(sweep.source).read_text(encoding="utf-8")
    except (OSError, ValueError):
        return yaml.safe_dump({"scenario": sweep.scenario, "points": [p.overrides for p in sweep.points]},
                              sort_keys=False)


def run_sweep(sweep: Sweep, out_dir: str | Path, backend: Backend | None = None, resume: bool = False,
              progress: bool = True) -> list[dict[str, str]]:
    """Run ``sweep`` into ``out_dir/results.csv`` (see the module docstring); returns its rows."""
    out_dir = check_output_dir(out_dir, "sweep")
    with claimed(out_dir):  # one sweep a folder: a second one at once is refused, not interleaved
        prepare_out_dir(out_dir, sweep.meta(), resume)
        jobs = [Job(p.id, {"index": p.index, **p.overrides}, p.config) for p in sweep.points]
        owned = backend is None
        backend = backend or ProcessBackend()
        try:
            return run_jobs(jobs, run_config, out_dir, backend, resume, progress, spec=_spec_text(sweep))
        finally:
            if owned:
                backend.close()
