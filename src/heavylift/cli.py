"""The ``heavylift`` command line.

Every user mistake (bad file, field, argument or value) ends in one line on stderr naming the
culprit and exit code 2; a run that finished but failed its task exits 1.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Sequence

from heavylift.exceptions import HeavyliftError

EXIT_OK = 0
EXIT_TASK_FAILED = 1
EXIT_BAD_INPUT = 2


def _cmd_plot_planner(args: argparse.Namespace) -> int:
    from heavylift.reports.planner_plots import write_planner_figures

    for path in write_planner_figures(Path(args.out)):
        print(path)
    return EXIT_OK


def _cmd_run(args: argparse.Namespace) -> int:
    print(f"heavylift: scenario '{args.scenario}' is not built yet", file=sys.stderr)
    return EXIT_TASK_FAILED


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="heavylift",
        description="Whole-body control of a dual-arm upper-body robot picking up heavy objects "
        "of unknown mass (BPB-CoM planner), simulated in MuJoCo.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser("run", help="run a scenario in closed loop and write a run folder")
    run.add_argument("scenario", help="a shipped scenario name (pickup, circle, ...) or a YAML path")
    run.add_argument("--out", default=None, help="run folder (default: runs/SCENARIO-PLANNER-seedN)")
    run.add_argument("--planner", choices=["bpb", "bp", "fixed", "none"], default=None)
    run.add_argument("--seed", type=int, default=None)
    run.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                     help="override a scenario field, e.g. object.mass=25 (repeatable)")
    run.set_defaults(func=_cmd_run)

    plot = sub.add_parser("plot", help="draw figures that need no simulation")
    plot_sub = plot.add_subparsers(dest="what", required=True, metavar="WHAT")
    planner = plot_sub.add_parser("planner", help="Fig. 2 (BPB and BP planners) and Fig. 8 curves")
    planner.add_argument("--out", default="figures", help="output folder [default: figures]")
    planner.set_defaults(func=_cmd_plot_planner)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args))
    except HeavyliftError as err:
        print(f"heavylift: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
