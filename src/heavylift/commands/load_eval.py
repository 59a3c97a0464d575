"""``heavylift load-eval RUN_DIR``: the load estimator (mass and CoM) replayed on a run's log and
judged against the plant's truth (issue 19)."""

from __future__ import annotations

import argparse
import json
import math


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4f}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _load_eval(args: argparse.Namespace) -> int:
    from heavylift.load_eval import evaluate_run_folder

    result = evaluate_run_folder(args.run_dir)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        width = max(len(k) for k in result)
        for key, value in result.items():
            print(f"  {key:<{width}} {_fmt(value)}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("load-eval", help="replay the load estimator (mass, CoM x/y) on a run's log against the truth")
    p.add_argument("run_dir", help="a run folder (heavylift run ... --out RUN_DIR)")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=_load_eval)
