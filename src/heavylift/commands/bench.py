"""``heavylift bench``: the control loop's cost against bare physics."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path


def _run(args: argparse.Namespace) -> int:
    from heavylift.benchmark import measure_loop

    result = measure_loop(rounds=args.rounds, overrides=args.overrides)
    if args.sweep:
        from heavylift.throughput import throughput_report

        result["sweep_throughput"] = throughput_report("pickup", args.sweep_runs)
    text = json.dumps(result, indent=2)
    print(text)
    if args.out:
        out = Path(args.out)
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", dir=out.parent)
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text + "\n")
        os.replace(tmp, out)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("bench", help="time the 1 kHz loop against bare mj_step (benchmarks/loop.py)")
    p.add_argument("--out", default=None, help="also write the JSON here")
    p.add_argument("--rounds", type=int, default=40, help="interleaved rounds of 100 ticks each [default: 40]")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a pickup scenario field, e.g. --set controller.kind=qp (repeatable)")
    p.add_argument("--sweep", action="store_true",
                   help="also measure sweep throughput: runs/minute with 1 and 2 worker processes")
    p.add_argument("--sweep-runs", type=int, default=3, help="pick-ups per worker for --sweep [default: 3]")
    p.set_defaults(func=_run)
