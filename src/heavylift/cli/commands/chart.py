"""``heavylift chart``: the load chart (largest box lifted per place, planner and plate radius)."""

from __future__ import annotations

import argparse
import math

from heavylift.cli.commands.sweep import add_backend_arguments
from heavylift.core.control.registry import DEFAULT_CONTROLLER
from heavylift.exceptions import ConfigError


#: Box x of a robot's default grid, about its own pick-up's box [m].
ROBOT_DX = (-0.04, 0.0, 0.04, 0.08)
#: Bounds of the chart's arguments.
MAX_CELLS = 10_000
MAX_MASS_KG = 1000.0
MAX_VALUES = 1000
MIN_RESOLUTION_KG = 0.01


#: The scenario field each value argument sets: its values are checked against that field's bounds.
ARGUMENT_FIELDS = {"x": "object.x", "z": "object.z", "radii": "plate.radius"}


def _count(name: str, text: str, count: str) -> int:
    try:
        n = int(count)
    except ValueError:
        raise ConfigError(f"--{name} {text!r}: the COUNT {count!r} of START:STOP:COUNT must be a whole number"
                          ) from None
    if not 1 <= n <= MAX_VALUES:
        raise ConfigError(f"--{name} {text!r}: the COUNT {n} of START:STOP:COUNT must be in [1, {MAX_VALUES}]")
    return n


def _spaced(name: str, text: str) -> list[float]:
    parts = text.split(":")
    if len(parts) != 3:
        raise ValueError
    start, stop, count = parts
    n = _count(name, text, count)
    a, b = float(start), float(stop)
    return [a] if n == 1 else [round(a + (b - a) * k / (n - 1), 6) for k in range(n)]


def parse_values(name: str, text: str) -> list[float]:
    """``START:STOP:COUNT`` (evenly spaced, both ends included) or ``A,B,C`` [m], each value within the
    bounds of the field it sets (:data:`ARGUMENT_FIELDS`)."""
    try:
        values = _spaced(name, text) if ":" in text else [float(v) for v in text.split(",") if v.strip()]
    except ConfigError:
        raise
    except ValueError:
        raise ConfigError(f"--{name} {text!r}: expected START:STOP:COUNT (e.g. 0.30:0.80:3) or a list A,B,C") from None
    if not values or not all(math.isfinite(v) for v in values):
        raise ConfigError(f"--{name} {text!r}: needs at least one finite value")
    if name in ARGUMENT_FIELDS:
        from heavylift.scenario.schema import SCHEMA

        key = ARGUMENT_FIELDS[name]
        section, leaf = key.split(".")
        field = SCHEMA[section][leaf]
        for v in values:
            if field.check is not None and not field.check(v):
                raise ConfigError(f"--{name} {text!r}: {v:g} is not a valid {key}: must be {field.rule}")
    return once(name, text, values)


def once(name: str, text: str, values: list) -> list:
    """``values`` if none repeats; a repeat is a ConfigError naming ``--name`` (two cells at one place
    would share a point id, which the sweep refuses only after its folder is made)."""
    if len(set(values)) != len(values):
        raise ConfigError(f"--{name} {text!r}: a value is given twice")
    return values


def _chart(args: argparse.Namespace) -> int:
    from heavylift.studies.chart import CHART_FILE, chart_cells, load_chart
    from heavylift.scenario.changes import as_mapping, parse_sets
    from heavylift.scenario.schema import CONTROLLER_KINDS, PLANNER_KINDS
    from heavylift.reports.chart_plots import write_chart_figures
    from heavylift.studies.executor import make_backend

    from heavylift.studies.chart import DEFAULT_X, DEFAULT_Z, robot_pickup

    robot_scenario = args.scenario if args.robot else None
    pickup = robot_pickup(args.robot, robot_scenario) if args.robot else None
    scenario = args.scenario if args.scenario is not None else "pickup"
    grid_x: tuple[float, ...]
    grid_z: tuple[float, ...]
    grid_r: tuple[float, ...]
    if pickup is None:
        grid_x, grid_z, grid_r = DEFAULT_X, DEFAULT_Z, (0.25,)
    else:  # about the robot's own pick-up: reach in x, a box 0.10 m lower, its plate
        grid_x = tuple(round(pickup.x + dx, 3) for dx in ROBOT_DX)
        grid_z, grid_r = (round(pickup.z - 0.10, 3), pickup.z), (pickup.radius,)
    xs = parse_values("x", args.x) if args.x is not None else list(grid_x)
    zs = parse_values("z", args.z) if args.z is not None else list(grid_z)
    radii = parse_values("radii", args.radii) if args.radii is not None else list(grid_r)
    planners = once("planners", args.planners, [p.strip() for p in args.planners.split(",") if p.strip()])
    for p in planners:
        if p not in PLANNER_KINDS:
            raise ConfigError(f"--planners: unknown planner {p!r} (known: {', '.join(PLANNER_KINDS)})")
    if not planners:
        raise ConfigError("--planners: name at least one planner")
    controllers = once("controllers", args.controllers, [c.strip() for c in args.controllers.split(",") if c.strip()])
    for c in controllers:
        if c not in CONTROLLER_KINDS:
            raise ConfigError(f"--controllers: unknown controller {c!r} (known: {', '.join(CONTROLLER_KINDS)})")
    if not controllers:
        raise ConfigError("--controllers: name at least one controller")
    base = as_mapping(parse_sets(args.overrides))  # the --set arguments, read once
    from heavylift.studies.chart import chart_jobs
    from heavylift.io.outputs import check_output_dir

    if not (0 < args.mass_max <= MAX_MASS_KG and math.isfinite(args.mass_max)):
        raise ConfigError(f"--mass-max must be in (0, {MAX_MASS_KG:g}] kg, got {args.mass_max}")
    if not args.resolution >= MIN_RESOLUTION_KG:
        raise ConfigError(f"--resolution must be >= {MIN_RESOLUTION_KG:g} kg, got {args.resolution}")
    cells = chart_cells(xs, zs, planners, radii, controllers)
    if len(cells) > MAX_CELLS:
        raise ConfigError(f"--x, --z, --planners, --controllers, --radii: {len(cells)} cells, more than {MAX_CELLS}")
    robot = args.robot or ""
    chart_jobs(cells, scenario, base, mass_max=args.mass_max, resolution=args.resolution, robot=robot,
               robot_scenario=robot_scenario)  # first
    out = check_output_dir(args.out, "chart")
    backend = make_backend(args.workers, args.ray)
    try:
        rows = load_chart(cells, out, backend, scenario=scenario, base=base, mass_max=args.mass_max,
                          resolution=args.resolution, resume=args.resume, progress=not args.quiet, robot=robot,
                          robot_scenario=robot_scenario)
    finally:
        backend.close()
    support = "plate"
    if pickup is not None:
        from heavylift.scenario.load import load_scenario
        from heavylift.sim.factories import support_of

        support = support_of(load_scenario(pickup.scenario, pickup.changes)).kind
    figures = write_chart_figures(out, rows, robot_mass=pickup.robot_mass if pickup is not None else None,
                                  table1=pickup is None, support=support)
    print(f"{'planner':<8}{'ctrl':<5}{'radius':>7}{'z':>6}{'x':>6}{'max kg':>9}{'/m_rob':>8}  limited by")
    for row in rows:
        ratio = float(row.get("payload_ratio") or "nan")
        print(f"{row['planner']:<8}{row.get('controller') or DEFAULT_CONTROLLER:<5}{float(row['plate.radius']):>7.2f}"
              f"{float(row['object.z']):>6.2f}{float(row['object.x']):>6.2f}{float(row['mass_max_kg']):>9.1f}"
              f"{ratio:>8.3f}  {row['limited_by']}"
              + (f" at {float(row['mass_fail_kg']):g} kg: {row['reason']}" if row.get("reason") else ""))
    print(f"-> {out / CHART_FILE}")
    for path in figures:
        print(f"-> {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from heavylift.studies.chart import DEFAULT_MASS_MAX, DEFAULT_RESOLUTION, DEFAULT_X, DEFAULT_Z

    def listing(values: tuple[float, ...]) -> str:
        return ",".join(f"{v:.2f}" for v in values)

    p = sub.add_parser("chart", help="load chart: the largest box lifted at each place, per planner and plate")
    p.add_argument("--x", default=None, help="box centre x values [m]: START:STOP:COUNT or A,B,C "
                   f"[default: {listing(DEFAULT_X)}; with --robot: its pick-up's x -0.04 ... +0.08]")
    p.add_argument("--z", default=None, help="box centre heights [m], as --x "
                   f"[default: {listing(DEFAULT_Z)}; with --robot: its pick-up's z and 0.10 m lower]")
    p.add_argument("--planners", default="bpb,bp,none", help="comma-separated planners [default: bpb,bp,none]")
    p.add_argument("--controllers", default=DEFAULT_CONTROLLER,
                   help="comma-separated controllers: jt (eq. 8), qp (the constrained QP) "
                   f"[default: {DEFAULT_CONTROLLER}]")
    p.add_argument("--radii", default=None, help="plate radii [m], as --x [default: 0.25; with --robot: its "
                   "pick-up's plate]")
    p.add_argument("--robot", default=None, metavar="NAME|FILE.yaml",
                   help="chart this robot from its own pick-up (pickup_NAME if shipped, else pickup with "
                        "robot.spec); rows add the payload-to-robot mass ratio")
    p.add_argument("--mass-max", type=float, default=DEFAULT_MASS_MAX,
                   help=f"heaviest box tried [kg] [default: {DEFAULT_MASS_MAX:g}]")
    p.add_argument("--resolution", type=float, default=DEFAULT_RESOLUTION,
                   help=f"bisection resolution [kg] [default: {DEFAULT_RESOLUTION:g}]")
    p.add_argument("--scenario", default=None, help="scenario the pick-ups start from [default: pickup; with "
                   "--robot: that robot's own pick-up, or this scenario with its box and tasks on that robot]")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a scenario field in every run, e.g. --set object.friction=0.8")
    p.add_argument("--out", default="charts/load", help="output folder [default: charts/load]")
    add_backend_arguments(p)
    p.set_defaults(func=_chart)
