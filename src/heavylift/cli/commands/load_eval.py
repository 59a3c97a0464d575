"""``heavylift load-eval RUN_DIR``: the load estimator (mass and CoM) replayed on a run's log and
judged against the plant's truth (issue 19)."""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any


def evaluate_run_folder(run_dir: str | Path) -> dict[str, Any]:
    """:func:`evaluate_load` of a run folder (its ``log.npz`` and ``config.yaml``)."""
    from heavylift.analysis.load_eval import evaluate_load
    from heavylift.exceptions import HeavyliftError
    from heavylift.reports.export import read_run_log
    from heavylift.scenario.run_folder import read_run_scenario, run_config_path

    run_dir = Path(run_dir)
    log = read_run_log(run_dir)
    config = read_run_scenario(run_dir)
    path = run_config_path(run_dir)
    if not config.object.present:
        raise HeavyliftError(f"{path}: object.present is false: there is no load to estimate")
    missing = [c for c in ("q", "qdot", "ft", "object_pos", "object_quat", "phase", "phases") if c not in log]
    if missing:
        raise HeavyliftError(f"{run_dir}: the log lacks the channel(s) {', '.join(missing)}")
    return evaluate_load(log, config)


def _fmt(value: object) -> str:
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.4f}"
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    return str(value)


def _load_eval(args: argparse.Namespace) -> int:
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
