"""``heavylift compare SCENARIO``: one scenario run with several CoM planners (and controllers), side by side.

Every planner gets a full run folder ``DIR/PLANNER`` (as ``heavylift run`` writes it); the
runs go to two worker processes. ``DIR`` then gets the comparison figures
(:mod:`heavylift.reports.compare_plots`) and ``compare.json`` (each run's summary and, for a
circle scenario, the consumed-torque ratios of the first planner to the last). Exit 1 if any
run failed its task.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from heavylift.analysis.run_summary import RunSummary
from heavylift.exceptions import ConfigError
from heavylift.scenario.changes import Change, parse_sets
from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import CONTROLLER_KINDS, PLANNER_KINDS, Scenario

COMPARE_FILE = "compare.json"
WORKERS = 2

#: (summary key, column title, format) of the printed table.
TABLE: list[tuple[str, str, str]] = [
    ("success", "success", "{}"),
    ("max_plate_tilt_deg", "tilt max [deg]", "{:.3f}"),
    ("zmp_x_peak_m", "ZMP x peak [m]", "{:.3f}"),
    ("zmp_margin_min_m", "ZMP margin min [m]", "{:.4f}"),  # the least F/T ZMP margin (issue 18's comparison)
    ("com_x_min_m", "CoM x min [m]", "{:.3f}"),
    ("com_x_max_m", "CoM x max [m]", "{:.3f}"),
    ("circle_com_x_min_m", "CoM x min [m]", "{:.3f}"),
    ("circle_com_x_max_m", "CoM x max [m]", "{:.3f}"),
    ("circle_com_z_min_m", "CoM z min [m]", "{:.3f}"),
    ("circle_com_z_max_m", "CoM z max [m]", "{:.3f}"),
    ("tau2_mean_Nm2", "Στ² mean [N²m²]", "{:.0f}"),
    ("tau2_near_Nm2", "Στ² near [N²m²]", "{:.0f}"),
    ("tau2_far_Nm2", "Στ² far [N²m²]", "{:.0f}"),
    ("tau2_mean_run_Nm2", "Στ² run mean [N²m²]", "{:.0f}"),
    ("tau2_mean_hold_Nm2", "Στ² hold mean [N²m²]", "{:.0f}"),
    ("track_err_rms_m", "palm err RMS [m]", "{:.4f}"),
    ("com_err_rms_m", "CoM err RMS [m]", "{:.4f}"),
    ("reach_palm_err_rms_m", "palm err reach [m]", "{:.4f}"),  # RMS over the approach (free motion)
    ("reach_com_x_err_rms_m", "CoM x err reach [m]", "{:.4f}"),
    ("object_lift_m", "object lift [m]", "{:.3f}"),
    ("qp_solve_failures", "QP failures", "{}"),
    ("qp_solve_us", "QP solve [µs]", "{0[median]:.0f}/{0[p99]:.0f}"),  # median/p99 of the solver call
    ("controller_tick_us", "ctrl tick [µs]", "{0[median]:.0f}/{0[p99]:.0f}"),  # median/p99 of its step
    ("wall_time_s", "wall time [s]", "{:.1f}"),
]
RATIO_KEYS = ("tau2_mean_Nm2", "tau2_near_Nm2", "tau2_far_Nm2")


def parse_planners(text: str) -> list[str]:
    """``bpb,bp`` → ``["bpb", "bp"]``; unknown, repeated or missing names are a ConfigError."""
    names = [p.strip() for p in text.split(",") if p.strip()]
    if not names:
        raise ConfigError(f"--planners {text!r}: name at least one planner ({', '.join(PLANNER_KINDS)})")
    for name in names:
        if name not in PLANNER_KINDS:
            raise ConfigError(f"--planners: unknown planner {name!r} (one of {', '.join(PLANNER_KINDS)})")
    if len(set(names)) != len(names):
        raise ConfigError(f"--planners {text!r}: a planner is named twice")
    return names


def parse_controllers(text: str) -> list[str]:
    """``jt,qp`` → ``["jt", "qp"]``; unknown, repeated or missing names are a ConfigError."""
    names = [c.strip() for c in text.split(",") if c.strip()]
    if not names:
        raise ConfigError(f"--controllers {text!r}: name at least one controller ({', '.join(CONTROLLER_KINDS)})")
    for name in names:
        if name not in CONTROLLER_KINDS:
            raise ConfigError(f"--controllers: unknown controller {name!r} (one of {', '.join(CONTROLLER_KINDS)})")
    if len(set(names)) != len(names):
        raise ConfigError(f"--controllers {text!r}: a controller is named twice")
    return names


def _run_one(config: Scenario, out_dir: str) -> RunSummary:
    """One planner's run folder (a top-level function, so spawned workers can import it)."""
    from heavylift.studies.runs import run_to_folder

    summary, _ = run_to_folder(config, Path(out_dir), progress=False, plots=True)
    return summary


def ratios(summaries: Mapping[str, Mapping[str, Any]], planners: list[str]) -> dict[str, float]:
    """Consumed-torque ratios of the first planner to the last (e.g. ``tau2_near_Nm2`` BPB/BP)."""
    if len(planners) < 2:
        return {}
    first, last = summaries[planners[0]], summaries[planners[-1]]
    out = {}
    for key in RATIO_KEYS:
        a, b = first.get(key), last.get(key)
        if isinstance(a, (int, float)) and isinstance(b, (int, float)) and b > 0 and math.isfinite(a):
            out[key.replace("_Nm2", "_ratio")] = float(a) / float(b)
    return out


def format_table(summaries: Mapping[str, Mapping[str, Any]], planners: list[str]) -> str:
    """The key summary numbers, one column per planner."""
    circle = any("tau2_mean_Nm2" in summaries[p] for p in planners)
    rows = [f"  {'':<18}" + "".join(f"{p:>12}" for p in planners)]
    if circle:
        rows[0] += "   (circle rows: over the full-speed turns)"
    for key, title, fmt in TABLE:
        if not any(summaries[p].get(key) is not None for p in planners) or (
                circle and key in ("com_x_min_m", "com_x_max_m")):
            continue
        cells = []
        for p in planners:
            v = summaries[p].get(key)
            ok = v is not None and not (isinstance(v, float) and not math.isfinite(v))
            cells.append(f"{fmt.format(v) if ok else 'n/a':>12}")
        rows.append(f"  {title:<18}" + "".join(cells))
    return "\n".join(rows)


def default_compare_dir(config: Scenario, controllers: Sequence[str | None], robot: str | None = None) -> Path:
    """``runs/compare-SCENARIO``; without ``--controllers`` (``[None]``) every run has the scenario's
    controller, and a qp comparison is ``runs/compare-SCENARIO-qp`` so it does not replace the jt one.
    ``robot``, a robot swapped in by ``--robot`` (on a scenario not its own), adds its name
    (``runs/compare-circle-g1``), so it does not replace the shipped robot's comparison."""
    from heavylift.studies.runs import controller_tag

    tag = controller_tag(config) if controllers == [None] else ""
    if robot:
        tag = f"-{Path(robot).stem}{tag}"
    return Path("runs") / f"compare-{config.name}{tag}"


def _write_json(path: Path, data: dict[str, Any]) -> None:
    from heavylift.io.outputs import write_atomically
    from heavylift.studies.runs import json_safe

    write_atomically(path, json.dumps(json_safe(data), indent=2) + "\n")


def compare_configs(args: argparse.Namespace) -> tuple[list[str], dict[str, Scenario], str | None]:
    """The runs of a comparison: one per planner and controller, named by what varies (``bpb``,
    or ``qp``, or ``bpb-qp``), each the scenario (``--robot``: :func:`robot_scenario`) resolved;
    and the robot swapped in by ``robot.spec`` (None for a scenario of the robot's own)."""
    from heavylift.cli.commands.run import robot_scenario

    planner_names = parse_planners(args.planners)
    controllers = parse_controllers(args.controllers) if args.controllers is not None else [None]
    scenario, robot = robot_scenario(args.scenario, getattr(args, "robot", None))
    changes = parse_sets(args.overrides)  # the --set arguments, read once
    planners, configs = [], {}
    for p in planner_names:
        for c in controllers:
            name = p if c is None else (c if len(planner_names) == 1 else f"{p}-{c}")
            extra = () if c is None else (Change("controller.kind", c, "--controllers", f"--controllers {c}"),)
            planners.append(name)
            configs[name] = load_scenario(scenario, [*robot, *changes, *extra], planner=p, seed=args.seed)
    return planners, configs, (args.robot if robot else None)


def _compare(args: argparse.Namespace) -> int:
    from heavylift.io.runlog import load_log
    from heavylift.reports.compare_plots import ComparedRun, write_compare_figures

    controllers = parse_controllers(args.controllers) if args.controllers is not None else [None]
    planners, configs, swapped = compare_configs(args)
    name = configs[planners[0]].name
    from heavylift.io.outputs import (
        check_output_dir,
        claimed,
        make_staging,
        process_pool,
        remove_quietly,
        replace_folder,
        staging_name,
    )
    from heavylift.scenario.bounds import run_folder_bytes
    from heavylift.studies.runs import earlier_folder

    out = check_output_dir(args.out if args.out is not None else default_compare_dir(configs[planners[0]], controllers,
                                                                                         swapped), "compare")
    folders = {p: out / p for p in planners}
    need = sum(run_folder_bytes(configs[p]) for p in planners)
    check_output_dir(out, "compare", need_bytes=need)
    if earlier_folder(out):
        print(f"replacing the earlier comparison in {out}", file=sys.stderr, flush=True)
    doing = "runs" if controllers != [None] else "running planners"  # with --controllers: the runs' names
    print(f"{name}: {doing} {', '.join(planners)} -> {out}", flush=True)
    # the whole comparison is built in a staging folder and renamed into place at the end:
    # a failure or a signal leaves nothing, a finished one replaces the old comparison at once
    staging = staging_name(out)
    with claimed(out):  # a second comparison on the same folder is refused now, not silently replaced later
        try:
            make_staging(staging, out)
            context = multiprocessing.get_context("spawn")  # no fork of a process holding MuJoCo state
            with process_pool(min(WORKERS, len(planners)), context) as pool:
                futures = {p: pool.submit(_run_one, configs[p], str(staging / p)) for p in planners}
                summaries = {p: futures[p].result() for p in planners}
            runs = [ComparedRun(p, load_log(staging / p / "log.npz"), configs[p], summaries[p]) for p in planners]
            figures = [out / path.name for path in write_compare_figures(staging, runs)]
            found = ratios(summaries, planners)
            _write_json(staging / COMPARE_FILE, {"scenario": name, "planners": planners,
                                                 "runs": {p: str(folders[p]) for p in planners},
                                                 "ratios": {"numerator": planners[0], "denominator": planners[-1],
                                                            **found} if found else {},
                                                 "summaries": summaries})
            replace_folder(staging, out, "compare")
        except BaseException:
            remove_quietly(staging)
            raise
    print(format_table(summaries, planners))
    for key, value in found.items():
        print(f"  {key} ({planners[0]}/{planners[-1]}): {value:.3f}")
    for path in figures:
        print(path)
    failed = [p for p in planners if not summaries[p]["success"]]
    if failed:
        print(f"task failed with planner {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("compare", help="run a scenario with several CoM planners and compare them (Fig. 5)")
    p.add_argument("scenario", help="a shipped scenario name (circle, pickup, ...) or a path to a YAML file")
    p.add_argument("--planners", default="bpb,bp",
                   help="comma-separated planners, ratios are first/last "
                        f"[default: bpb,bp; from {', '.join(PLANNER_KINDS)}]")
    p.add_argument("--controllers", default=None,
                   help=f"comma-separated controllers, each run with every planner [default: the scenario's; "
                        f"from {', '.join(CONTROLLER_KINDS)}]")
    p.add_argument("--out", default=None, help="output folder [default: runs/compare-SCENARIO, "
                   "runs/compare-SCENARIO-CONTROLLER for a controller other than jt without --controllers]")
    p.add_argument("--seed", type=int, default=None, help="override the scenario's seed")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field for every run, e.g. --set plate.radius=0.2 (repeatable)")
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="compare on this robot: its own version of the scenario where one is shipped "
                        "(pickup -> pickup_NAME, circle -> circle_NAME), else that scenario with "
                        "robot.spec=NAME (as run and chart)")
    p.set_defaults(func=_compare)
