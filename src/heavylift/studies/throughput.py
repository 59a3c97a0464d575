"""Sweep throughput: closed-loop runs per minute on 1 and 2 local worker processes and on a 2-node
local Ray cluster (not yet: see below), and the fixed cost of one run (:mod:`heavylift.studies.run_cost`).

    uv run python benchmarks/sweep_throughput.py [--runs-per-worker 3] [--scenario pickup] [--out FILE.json]
    uv run heavylift bench --sweep      (the loop benchmark and this one, in one JSON)

The same sweep engine as ``heavylift sweep`` (spawned workers, results appended as they finish)
runs ``runs-per-worker × workers`` identical pick-ups (seeds 0, 1, ...; no sensor noise, so
each is the same work). Reported per worker count: the wall time from the call to the last row,
runs per minute, and the steady rate (from the first finished run to the last, which leaves out
starting the workers). Because the machine may be shared, the same two measurements are made
for a pure-Python CPU loop (1 process, then 2 at once) just before: the ratio it gets is the
most that this machine gives two processes at that moment, and the sweep's ratio should be read
against it. The target of the issue is 2 workers ≥ 1.8 × 1 worker.

Not measured yet: a 2-node local Ray cluster (``ray.cluster_utils.Cluster``, two 1-CPU nodes on
127.0.0.1): on this machine the driver kept looking for the cluster's GCS at the machine's own
address instead of loopback and never connected.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from heavylift.studies.append_table import TIMINGS_FILE, read_table
from heavylift.studies.executor import Backend, ProcessBackend
from heavylift.studies.run_cost import fixed_costs
from heavylift.studies.sweep import run_sweep
from heavylift.studies.sweep_spec import build_sweep

TARGET = 1.8


def _burn(seconds_hint: float) -> float:
    start = time.perf_counter()
    total = 0
    for i in range(int(6_000_000 * seconds_hint)):
        total += i * i
    return time.perf_counter() - start


def machine_parallelism(seconds: float = 1.5) -> dict[str, float]:
    """How much two CPU-bound processes get at once here, against one [ratio of rates]."""
    ctx = multiprocessing.get_context("spawn")
    with ctx.Pool(1) as pool:
        one = pool.map(_burn, [seconds])[0]
    with ctx.Pool(2) as pool:
        two = max(pool.map(_burn, [seconds, seconds]))
    return {"cpu_loop_1_s": one, "cpu_loop_2_s": two, "cpu_loop_ratio": 2 * one / two}


def measure(scenario: str, workers: int, runs: int, backend: Backend | None = None) -> dict[str, Any]:
    """``runs`` identical runs of ``scenario`` on ``workers`` processes (or on ``backend``)."""
    sweep = build_sweep(scenario, [{"seed": s} for s in range(runs)], where="benchmark")
    with tempfile.TemporaryDirectory() as tmp:
        start = time.perf_counter()
        run_sweep(sweep, Path(tmp), backend or ProcessBackend(workers), progress=False)
        wall = time.perf_counter() - start
        timings = read_table(Path(tmp) / TIMINGS_FILE)
    per_run = [float(r["wall_time_s"]) for r in timings]
    finished = sorted(float(r["finished_unix_s"]) for r in timings)
    # after the first wave (one run per worker), which also pays for starting the workers
    steady = 60.0 * (runs - workers) / (finished[-1] - finished[workers - 1]) if runs > workers else float("nan")
    return {"workers": workers, "runs": runs, "wall_s": wall, "runs_per_minute": 60.0 * runs / wall,
            "steady_runs_per_minute": steady, "mean_run_wall_s": sum(per_run) / len(per_run)}


def throughput_report(scenario: str = "pickup", runs_per_worker: int = 3) -> dict[str, Any]:
    """Runs per minute with 1 and 2 workers, against what a pure-Python loop gets from 2 processes;
    and the fixed cost of one run."""
    load_before = os.getloadavg()[0]
    costs = fixed_costs(scenario)
    machine = machine_parallelism()
    results = [measure(scenario, w, runs_per_worker * w) for w in (1, 2)]
    one, two = results
    ratio = two["runs_per_minute"] / one["runs_per_minute"]
    steady_ratio = two["steady_runs_per_minute"] / one["steady_runs_per_minute"]
    report = {"scenario": scenario, "cpus": os.cpu_count(), "load_average_before": load_before,
              "fixed_costs": costs, **machine, "results": results, "speedup_2_over_1": ratio,
              "steady_speedup_2_over_1": steady_ratio, "target": TARGET, "target_met": ratio >= TARGET}
    report["load_average_after"] = os.getloadavg()[0]
    return report


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs-per-worker", type=int, default=3)
    parser.add_argument("--scenario", default="pickup")
    parser.add_argument("--out", default=None, help="also write the numbers to this JSON file")
    args = parser.parse_args(argv)
    if args.out is not None:  # checked before minutes of runs: replaces only a file this script wrote
        from heavylift.io.outputs import check_output_file

        check_output_file(args.out, lambda p: '"speedup_2_over_1"' in p.read_text(errors="replace")[:100_000],
                          "a throughput JSON file")
    report = throughput_report(args.scenario, args.runs_per_worker)
    machine, results = report, report["results"]
    ratio, steady_ratio = report["speedup_2_over_1"], report["steady_speedup_2_over_1"]
    load_before = report["load_average_before"]
    print(f"machine: {os.cpu_count()} CPUs, load average {load_before:.2f} before; a pure-Python loop "
          f"gets {machine['cpu_loop_ratio']:.2f}x with 2 processes")
    for r in results:
        print(f"{r['workers']} worker(s): {r['runs']} runs of {args.scenario} in {r['wall_s']:.1f} s = "
              f"{r['runs_per_minute']:.1f} runs/min, steady {r['steady_runs_per_minute']:.1f} runs/min "
              f"(a run takes {r['mean_run_wall_s']:.1f} s in its worker)")
    print(f"2 workers / 1 worker = {ratio:.2f}x overall, {steady_ratio:.2f}x steady "
          f"(target {TARGET}x: {'met' if ratio >= TARGET else 'NOT met'})")
    c = report["fixed_costs"]
    print(f"fixed cost: imports {c['import_s']:.2f} s once per worker; per run {c['sweep_fixed_per_run_s']:.2f} s "
          f"({100 * c['sweep_fixed_share']:.1f} % of a run; scene compile {c['scene_compile_ms']:.0f} ms, "
          f"copying a compiled model {c['model_copy_ms']:.0f} ms); the figures of a run folder "
          f"{c['folder_plots_s'] - c['folder_no_plots_s']:.1f} s, which sweeps never write")
    if args.out is not None:
        from heavylift.io.outputs import write_atomically

        write_atomically(args.out, json.dumps(report, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
