"""``heavylift plot planner``: figures that need no simulation."""

from __future__ import annotations

import argparse


def _planner(args: argparse.Namespace) -> int:
    from heavylift.io.outputs import check_output_dir
    from heavylift.reports.planner_plots import write_planner_figures

    for path in write_planner_figures(check_output_dir(args.out, "plot")):
        print(path)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    plot = sub.add_parser("plot", help="draw figures that need no simulation")
    what = plot.add_subparsers(dest="what", required=True, metavar="WHAT")
    planner = what.add_parser("planner", help="Fig. 2 (BPB and BP planners) and Fig. 8 reference curves")
    planner.add_argument("--out", default="figures", help="output folder [default: figures]")
    planner.set_defaults(func=_planner)
