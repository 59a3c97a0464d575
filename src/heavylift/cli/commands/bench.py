"""``heavylift bench``: the control loop's cost against bare physics."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from heavylift.exceptions import ParameterError

#: Bounds of the arguments: a benchmark of at most a few hours.
MAX_ROUNDS = 100_000
MAX_SWEEP_RUNS = 100


def is_bench_json(path: Path) -> bool:
    """Whether ``path`` is a JSON file ``heavylift bench`` wrote (the only kind ``--out`` replaces)."""
    try:
        data = json.loads(path.read_bytes()[:1_000_000].decode("utf-8"))
    except (OSError, ValueError):
        return False
    return isinstance(data, dict) and "machine" in data and "closed_loop_tick_us" in data


def _run(args: argparse.Namespace) -> int:
    from heavylift.scenario.changes import as_changes, parse_sets
    from heavylift.studies.benchmark import bench_report, measure_loop
    from heavylift.io.outputs import check_output_file, write_atomically

    if not 1 <= args.rounds <= MAX_ROUNDS:
        raise ParameterError(f"--rounds must be in [1, {MAX_ROUNDS}], got {args.rounds}")
    if not 1 <= args.sweep_runs <= MAX_SWEEP_RUNS:
        raise ParameterError(f"--sweep-runs must be in [1, {MAX_SWEEP_RUNS}], got {args.sweep_runs}")
    if args.out is not None:  # before a minute of timing, not after it
        check_output_file(args.out, is_bench_json, "a heavylift bench JSON file")
    changes = parse_sets(args.overrides)  # the --set arguments, read once
    if args.robot:  # that robot's own pick-up (heavylift.studies.chart.robot_pickup), alone
        from heavylift.studies.chart import robot_pickup

        pickup = robot_pickup(args.robot)
        result = measure_loop(rounds=args.rounds, scenario=pickup.scenario,
                              changes=[*as_changes(pickup.changes), *changes])
    else:  # the default pick-up, and every shipped profile's own under "robots"
        result = bench_report(rounds=args.rounds, changes=changes,
                              progress=lambda what: print(f"bench: {what}", file=sys.stderr, flush=True))
    if args.sweep:
        from heavylift.studies.throughput import throughput_report

        result["sweep_throughput"] = throughput_report("pickup", args.sweep_runs)
    text = json.dumps(result, indent=2)
    print(text)
    if args.out is not None:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(out, text + "\n")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the 1 kHz loop against bare mj_step (benchmarks/loop.py)")
    p.add_argument("--out", default=None, help="also write the JSON here")
    p.add_argument("--rounds", type=int, default=40, help="interleaved rounds of 100 ticks each [default: 40]")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a pickup scenario field, e.g. --set controller.kind=qp (repeatable)")
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="time only this robot's own pick-up (pickup_NAME if shipped, else pickup with robot.spec); "
                        "default: the default pick-up and every shipped profile's own (under 'robots')")
    p.add_argument("--sweep", action="store_true",
                   help="also measure sweep throughput: runs/minute with 1 and 2 worker processes")
    p.add_argument("--sweep-runs", type=int, default=3, help="pick-ups per worker for --sweep [default: 3]")
    p.set_defaults(func=_run)
