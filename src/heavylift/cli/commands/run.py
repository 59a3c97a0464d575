"""``heavylift run SCENARIO``: one closed-loop run, written to a run folder."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from heavylift.scenario.changes import Change, parse_sets
from heavylift.scenario.load import load_scenario, shipped_scenarios
from heavylift.scenario.schema import PLANNER_KINDS


def add_scenario_arguments(p: argparse.ArgumentParser) -> None:
    """The scenario, planner, seed and --set arguments shared by every command that runs one."""
    p.add_argument("scenario", help=f"a shipped scenario name ({', '.join(shipped_scenarios())}) "
                                    "or a path to a YAML file")
    p.add_argument("--planner", choices=PLANNER_KINDS, default=None, help="override planner.kind")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field, e.g. --set object.mass=25 (repeatable)")
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="swap the robot: a shipped profile (heavylift robots) or a mapping YAML "
                        "(the same as --set robot.spec=...)")


def robot_change(robot: str) -> Change:
    """``--robot NAME|FILE.yaml`` as the change it stands for: ``robot.spec``."""
    return Change("robot.spec", robot, "--robot", f"--robot {robot}")


def robot_scenario(scenario: str, robot: str | None) -> tuple[str, tuple[Change, ...]]:
    """The scenario and changes ``--robot NAME|FILE.yaml`` stands for, as ``heavylift chart``
    reads it: a scenario ``SCENARIO`` becomes the robot's own ``SCENARIO_NAME`` where one is
    shipped (``pickup`` -> ``pickup_g1``, ``circle`` -> ``circle_talos``); any other scenario (or
    a robot without its own version of it) is run with ``robot.spec=NAME``. A robot that is
    neither a shipped profile nor a valid mapping file is a ConfigError naming ``--robot``.
    """
    from heavylift.exceptions import ConfigError, RobotSpecError

    if robot is None:
        return scenario, ()
    if not robot.strip():
        raise ConfigError("--robot: empty; name a shipped profile (heavylift robots) or a mapping YAML")
    from heavylift.robots.checks import load_robot_spec

    try:
        load_robot_spec(robot)
    except RobotSpecError as err:
        raise ConfigError(f"--robot {robot!r}: {err}") from None
    own = f"{scenario}_{robot}"
    if own in shipped_scenarios():
        return own, ()
    return scenario, (robot_change(robot),)


def scenario_changes(args: argparse.Namespace) -> tuple[Change, ...]:
    """The --set arguments, read once, with --robot in front (a later --set robot.spec wins)."""
    robot = getattr(args, "robot", None)
    return ((robot_change(robot),) if robot else ()) + parse_sets(args.overrides)


def _run(args: argparse.Namespace) -> int:
    from heavylift.io.outputs import check_output_dir
    from heavylift.studies.runs import controller_tag, default_run_dir, earlier_folder, run_to_folder, summary_table

    if args.out is not None:
        check_output_dir(args.out, "run")
    config = load_scenario(args.scenario, scenario_changes(args), planner=args.planner, seed=args.seed)
    out = Path(args.out) if args.out is not None else default_run_dir(config)
    check_output_dir(out, "run")
    if earlier_folder(out):
        print(f"replacing the earlier run in {out}", file=sys.stderr)
    summary, folder = run_to_folder(config, out, progress=not args.quiet, plots=not args.no_plots, video=args.video,
                                    realtime=args.realtime)
    controller = f", controller {config.controller.kind}" if controller_tag(config) else ""
    print(f"{config.name} with planner {config.planner.kind}{controller} -> {folder}")
    print(summary_table(summary))
    if "realtime" in summary:
        rt = summary["realtime"]
        print(f"real time at {rt['rate_hz']:g} Hz: {rt['missed_deadlines']} of {rt['ticks']} deadlines missed, "
              f"tick latency median {rt['tick_latency_us']['p50']:.0f} µs, p99 {rt['tick_latency_us']['p99']:.0f} µs "
              f"(summary.json 'realtime')")
    if not summary["success"]:
        print(f"task failed: {summary.get('reason') or 'see summary.json'}", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("run", help="run a scenario in closed loop and write a run folder")
    add_scenario_arguments(p)
    p.add_argument("--out", default=None, help="run folder [default: runs/SCENARIO-PLANNER-seedN; "
                   "runs/SCENARIO-PLANNER-CONTROLLER-seedN for a controller other than jt]")
    p.add_argument("--no-plots", action="store_true", help="skip the figures (faster)")
    p.add_argument("--video", action="store_true",
                   help="also replay the log offscreen into video.mp4 and snapshots.png (needs EGL or OSMesa)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.add_argument("--realtime", action="store_true",
                   help="pace the loop to the wall clock at the control rate (1 kHz) and report missed deadlines "
                        "and tick-latency percentiles in summary.json 'realtime'")
    p.set_defaults(func=_run)
