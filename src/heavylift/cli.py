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


def _cmd_model(args: argparse.Namespace) -> int:
    from heavylift.model import RobotModel

    robot = RobotModel(args.model) if args.model else RobotModel()
    print(robot_table(robot))
    print(f"total mass above the base F/T sensor: {robot.mass:.2f} kg")
    return EXIT_OK


def robot_table(robot: "RobotModel") -> str:  # noqa: F821
    """Markdown table of the joints in paper order: range, torque limit, damping, child mass."""
    import mujoco
    import numpy as np

    from heavylift.model import JOINT_NAMES

    m = robot.model
    rows = ["| # | joint | range [deg] | torque limit [N·m] | damping [N·m·s/rad] | link mass [kg] |",
            "|---|---|---|---|---|---|"]
    for i, name in enumerate(JOINT_NAMES):
        jid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name)
        lo, hi = np.degrees(m.jnt_range[jid])
        dof = m.jnt_dofadr[jid]
        rows.append(f"| {i} | {name} | {lo:.0f} … {hi:.0f} | {robot.torque_limit[i]:.0f} | "
                    f"{m.dof_damping[dof]:.1f} | {m.body_mass[m.jnt_bodyid[jid]]:.2f} |")
    return "\n".join(rows)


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

    model = sub.add_parser("model", help="print the robot's joints, limits and masses")
    model.add_argument("--model", default=None, help="robot MJCF file [default: the shipped robot]")
    model.set_defaults(func=_cmd_model)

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
