"""``heavylift run SCENARIO``: one closed-loop run, written to a run folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import PLANNER_KINDS


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The scenario, planner, seed and --set arguments shared by every command that runs one."""
    p.add_argument("scenario", help="a shipped scenario name (pickup, ...) or a path to a YAML file")
    p.add_argument("--planner", choices=PLANNER_KINDS, default=None, help="override planner.kind")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set object.mass=25 (repeatable)")


def _run(args: argparse.Namespace) -> int:
    from heavylift.io.outputs import check_output_dir
    from heavylift.studies.runs import run_to_folder, summary_table

    if args.out is not None:
        check_output_dir(args.out, "run")
    config = load_scenario(args.scenario, args.overrides, planner=args.planner, seed=args.seed)
    summary, folder = run_to_folder(config, Path(args.out) if args.out is not None else None,
                                    progress=not args.quiet, plots=not args.no_plots, video=args.video)
    print(f"{config['name']} with planner {config['planner']['kind']} -> {folder}")
    print(summary_table(summary))
    if not summary["success"]:
        print(f"task failed: {summary.get('reason') or 'see summary.json'}", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a scenario in closed loop and write a run folder")
    add_scenario_arguments(p)
    p.add_argument("--out", default=None, help="run folder [default: runs/SCENARIO-PLANNER-seedN]")
    p.add_argument("--no-plots", action="store_true", help="skip the figures (faster)")
    p.add_argument("--video", action="store_true",
                   help="also replay the log offscreen into video.mp4 and snapshots.png (needs EGL or OSMesa)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_run)
