"""Sweep throughput: closed-loop runs per minute on 1 and 2 local worker processes and on a 2-node
local Ray cluster (when Ray is installed), and the fixed cost of one run (:mod:`heavylift.studies.run_cost`).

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

The 2-node Ray cluster (:func:`local_ray_cluster`): ``ray start --head`` and a second ``ray start``
joining it, one CPU each, both on the loopback address 127.0.0.2, token authentication off (the
cluster is reachable from this machine only). Not 127.0.0.1: Ray rewrites that address to the
machine's own network address (``services.resolve_ip_for_localhost``), where a sandboxed machine's
raylet never registers with the GCS, which is why the first try timed out; any other 127/8 address
is taken as given. The cluster's processes are the ones whose command line names its own
temporary directory, and only those are stopped afterwards (``ray stop`` would stop every Ray
cluster of the user). On a loaded machine a raylet may miss Ray's fixed 30 s to register, or crash
while starting (``node_manager.cc`` check failures seen at load 10-12): starting is tried three
times, and the whole cluster measurement twice (a node that dies mid-run included); then the
report's ``ray_cluster`` says ``skipped`` and why, in one line.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import multiprocessing
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any, Iterator

from heavylift.studies.append_table import TIMINGS_FILE, read_table
from heavylift.studies.executor import (
    RAY_GCS_PORT_WAIT,
    RAY_START_ATTEMPTS,
    RAY_START_PAUSE_S,
    Backend,
    ProcessBackend,
    RayStartError,
    environment,
)
from heavylift.studies.run_cost import fixed_costs
from heavylift.studies.sweep import run_sweep
from heavylift.studies.sweep_spec import SweepError, build_sweep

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


#: The loopback address of the local Ray cluster (not 127.0.0.1, which Ray rewrites: see the module doc).
RAY_LOOPBACK = "127.0.0.2"


def _cluster_pids(temp_dir: str) -> list[int]:
    """Processes whose command line names ``temp_dir`` (Linux /proc; the Ray cluster started there)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit() and int(entry.name) != os.getpid():
            try:
                if temp_dir.encode() in (entry / "cmdline").read_bytes():
                    pids.append(int(entry.name))
            except OSError:
                continue
    return pids


def _stop_cluster(temp: str) -> None:
    """Stop the processes of the cluster started in ``temp`` (and nothing else), remove ``temp``."""
    for sig in (signal.SIGTERM, signal.SIGKILL):
        pids = _cluster_pids(temp)
        for pid in pids:
            with contextlib.suppress(OSError):
                os.kill(pid, sig)
        if pids:
            time.sleep(3.0)
    shutil.rmtree(temp, ignore_errors=True)


def _why(err: BaseException) -> str:
    """One line of what a failed ``ray start`` (or connection) said."""
    said = getattr(err, "stderr", None) or b""
    lines = said.decode(errors="replace").strip().splitlines() if isinstance(said, bytes) else []
    text = lines[-1] if lines else (str(err).strip().splitlines() or [""])[0]
    return f"{type(err).__name__}" + (f" ({text[:200]})" if text else "")


def _start_cluster(ray_exe: str, nodes: int, port: int, ip: str) -> tuple[str, dict[str, str]]:
    """``ray start`` the head and ``nodes - 1`` nodes joining it, in a new temporary directory;
    returns that directory and the environment. A failure stops what did start and raises."""
    temp = tempfile.mkdtemp(prefix="heavylift-ray-")
    # Ray waits a fixed 30 s for a raylet to register (2.x): a loaded machine may need more, which
    # the caller's retry gives; the GCS port wait is raised from 30 s to 120 s
    env = {RAY_GCS_PORT_WAIT: "120", **os.environ, "RAY_NODE_IP_ADDRESS": ip, "RAY_AUTH_MODE": "disabled",
           "RAY_TMPDIR": temp}
    common = [f"--node-ip-address={ip}", "--num-cpus=1", "--disable-usage-stats"]
    try:
        subprocess.run([ray_exe, "start", "--head", f"--port={port}", "--include-dashboard=false",
                        f"--temp-dir={temp}", *common], env=env, check=True, capture_output=True, timeout=300)
        for _ in range(nodes - 1):
            subprocess.run([ray_exe, "start", f"--address={ip}:{port}", *common], env=env, check=True,
                           capture_output=True, timeout=300)
    except BaseException:
        _stop_cluster(temp)
        raise
    return temp, env


@contextlib.contextmanager
def local_ray_cluster(nodes: int = 2, port: int = 46379, ip: str = RAY_LOOPBACK,
                      attempts: int = RAY_START_ATTEMPTS, pause_s: float = RAY_START_PAUSE_S,
                      failures: list[str] | None = None) -> Iterator[str]:
    """A Ray cluster of ``nodes`` one-CPU nodes on this machine's loopback address; yields its address.

    Starting it is tried ``attempts`` times (on a loaded machine a raylet may miss Ray's 30 s to
    register, or crash while starting); each failed try's processes are stopped before the next.
    A cluster that never starts is one :class:`heavylift.studies.executor.RayStartError` line;
    ``failures``, if given, gets one line per failed try.
    The driver is pointed at the same address (``RAY_NODE_IP_ADDRESS``) while the cluster runs;
    on exit the cluster's own processes (and nothing else) are stopped and its directory removed.
    """
    ray_exe = shutil.which("ray") or str(Path(sys.executable).with_name("ray"))
    last = ""
    for attempt in range(attempts):
        try:
            temp, _ = _start_cluster(ray_exe, nodes, port, ip)
            break
        except (subprocess.SubprocessError, OSError) as err:
            last = _why(err)
            if failures is not None:
                failures.append(last)
            if attempt + 1 < attempts:
                time.sleep(pause_s * 2 ** attempt)
    else:
        raise RayStartError(f"the local {nodes}-node Ray cluster did not start after {attempts} tries "
                            f"(last: {last})")
    try:
        with environment({"RAY_NODE_IP_ADDRESS": ip, "RAY_AUTH_MODE": "disabled"}, override=True):
            yield f"{ip}:{port}"
    finally:
        _stop_cluster(temp)


def ray_cluster_throughput(scenario: str, runs: int, nodes: int = 2, attempts: int = 2) -> dict[str, Any]:
    """``runs`` runs of ``scenario`` as Ray tasks on a local ``nodes``-node cluster, or why not.

    A cluster that does not start, a driver that cannot join it, or a node that dies during the
    runs (a raylet crash under load) is tried again with a new cluster, ``attempts`` times in
    all; then the report says ``skipped`` and why, in one line, instead of a traceback.
    """
    try:
        import ray
    except ImportError:
        return {"nodes": nodes, "skipped": "Ray is not installed (the 'ray' extra)"}
    from heavylift.studies.executor import RayBackend

    why = ""
    failed: list[str] = []  # every failed try, of the cluster's start or of a whole measurement
    for _ in range(attempts):
        try:
            with local_ray_cluster(nodes, failures=failed) as address:
                backend = RayBackend(address)
                try:
                    alive = [n for n in ray.nodes() if n["Alive"]]
                    result = measure(scenario, nodes, runs, backend=backend)
                finally:
                    backend.close()
            return {**result, "nodes": len(alive), "address": address, "cpus_per_node": 1,
                    "failed_tries": failed}
        except (SweepError, ray.exceptions.RayError) as err:  # RayStartError is a SweepError
            text = str(err).strip()
            why = f"{type(err).__name__}: {text.splitlines()[0][:300] if text else ''}"
            failed.append(why)
    return {"nodes": nodes, "skipped": f"the local Ray cluster failed {attempts} times (last: {why})",
            "failed_tries": failed}


def throughput_report(scenario: str = "pickup", runs_per_worker: int = 3) -> dict[str, Any]:
    """Runs per minute with 1 and 2 workers, against what a pure-Python loop gets from 2 processes;
    and the fixed cost of one run."""
    load_before = os.getloadavg()[0]
    costs = fixed_costs(scenario)
    machine = machine_parallelism()
    results = [measure(scenario, w, runs_per_worker * w) for w in (1, 2)]
    ray_cluster = ray_cluster_throughput(scenario, 2 * runs_per_worker)
    one, two = results
    ratio = two["runs_per_minute"] / one["runs_per_minute"]
    steady_ratio = two["steady_runs_per_minute"] / one["steady_runs_per_minute"]
    report = {"scenario": scenario, "cpus": os.cpu_count(), "load_average_before": load_before,
              "fixed_costs": costs, **machine, "results": results, "speedup_2_over_1": ratio,
              "steady_speedup_2_over_1": steady_ratio, "target": TARGET, "target_met": ratio >= TARGET,
              "ray_cluster": ray_cluster}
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
    rc = report["ray_cluster"]
    print(f"2-node local Ray cluster: {rc['skipped']}" if "skipped" in rc else
          f"2-node local Ray cluster ({rc['address']}, 1 CPU a node): {rc['runs']} runs in {rc['wall_s']:.1f} s = "
          f"{rc['runs_per_minute']:.1f} runs/min, steady {rc['steady_runs_per_minute']:.1f} runs/min")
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
