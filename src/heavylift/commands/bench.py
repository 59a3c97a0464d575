"""``heavylift bench``: the control loop's cost against bare physics."""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path


def _run(args: argparse.Namespace) -> int:
    from heavylift.benchmark import measure_loop

    result = measure_loop(rounds=args.rounds)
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
    p.set_defaults(func=_run)
