"""Load charts, as cranes have: the heaviest box the robot lifts at each place, per planner.

For a box centred at (x, z) in front of the robot, :func:`largest_mass` bisects the object mass
between 0 and ``mass_max`` [kg] down to ``resolution`` [kg], each probe a full closed-loop
pick-up, and keeps the largest mass whose run succeeded (``summary["success"]``: at its lift
target, held to the end, plate not tipped) without rocking the plate (its rim left the floor by
more than ``success.max_rim_lift_mm``). That is done for every planner, controller (``jt``: eq. 8;
``qp``: the constrained QP, :mod:`heavylift.core.control.qp.controller`) and plate radius asked for.

The pick-up is the paper's Table 1 sequence (approach and squeeze in the box's frame, raise it
0.08 m, then bring it to the body at (0.20, ±0.20) m), with the final height
``max(0.60, z + 0.10)`` m so that boxes above the Table 1 height still go up, and a 2 s final hold
(Table 1: 6 s) to keep the chart affordable. The chart's box is 0.10 m deep (x) × 0.30 m wide (y,
the Table 1 squeeze) × 0.18 m tall: shallow enough to stand in front of a 0.25 m plate at
x = 0.30 m and low enough to stand (on a 1 cm support) at z = 0.10 m, neither of which the
0.20 m Table 1 box can. A place where the box would overlap the plate is left out (``n/a``).

Another robot (``robot``: a profile name or mapping YAML, issue 16) is charted from its own
pick-up: its shipped ``pickup_NAME`` scenario (else ``pickup`` with ``robot.spec``: the mapping's
``pickup:`` section or the suggested one), or the scenario given with it, with that scenario's box
and task list, the world-frame targets moved up with the box
(:func:`shifted_tasks`); each row also gives the payload-to-robot mass ratio.

Success is assumed monotone in mass (what a lighter box cannot do, a heavier one cannot
either): each cell costs one probe at ``resolution`` (if even that fails the cell is 0 kg, done)
plus ``log2(mass_max / resolution)`` probes.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from heavylift.core.control.registry import DEFAULT_CONTROLLER
from heavylift.exceptions import ConfigError
from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import Scenario
from heavylift.scenario.segments import TaskSpec
from heavylift.studies.append_table import Job
from heavylift.io.outputs import check_output_dir, claimed
from heavylift.studies.executor import Backend, ProcessBackend, prepare_out_dir, run_jobs
from heavylift.studies.sweep import run_config
from heavylift.studies.sweep_spec import point_id

CHART_FILE = "chart.csv"
CHART_PLANNERS = ("bpb", "bp", "none")
CHART_BOX = (0.10, 0.30, 0.18)
"""The chart's box, depth (x) × width (y) × height (z) [m]."""

TABLE1_POINT = (0.60, 0.20, 20.0)
"""The paper's Table 1 pick-up: box centre x, z [m] and mass [kg], marked on the chart."""

DEFAULT_X = (0.30, 0.55, 0.60, 0.65, 0.70, 0.80)
"""Box x of the default grid [m]: refined over 0.55-0.70, where reach makes the limit change fast
(a 20.9 kg box tipped the plate at x 0.665 m that a 0.30/0.55/0.80 grid never probed)."""
DEFAULT_Z = (0.10, 0.60)
DEFAULT_MASS_MAX = 64.0
DEFAULT_RESOLUTION = 0.5

#: What ended the lift at the first mass that failed.
TIPPED, ROCKED, DROPPED, NOT_LIFTED = "tipped", "rocked", "dropped", "not lifted"
#: A box dropped or not lifted while the arms' commands sat at their torque limits (on G1 and
#: TALOS the 3-6.6 N·m wrists, issue 16): the arms, not balance, were the limit.
TORQUE = "torque"
TORQUE_SHARE_PCT = 1.0
"""Share of ticks with a command at a joint's limit above which a failed lift was torque-bound [%]
(issue 16: "no torque command beyond the model's effort limits for more than 1 % of ticks")."""
NONE_FOUND = "none up to mass_max"
NO_ROOM = "n/a: the box would overlap the plate"


@dataclass(frozen=True)
class ChartCell:
    """One place of the chart for one planner, plate and controller (``jt``: eq. 8, ``qp``)."""

    planner: str
    radius: float  # plate radius [m]
    x: float  # box centre x [m]
    z: float  # box centre height [m]
    controller: str = DEFAULT_CONTROLLER  # controller.kind


def lift_height(z: float) -> float:
    """Height the hands bring the box to at the end of the pick-up [m]."""
    return max(0.60, z + 0.10)


def chart_tasks(z: float) -> list[dict[str, Any]]:
    """The Table 1 task sequence for a box at height ``z`` [m] (see the module docstring)."""
    up = round(lift_height(z), 6)
    return [
        {"phase": "settle", "hold": 1.0},
        {"phase": "approach", "frame": "object", "left": [0.0, 0.20, 0.0], "right": [0.0, -0.20, 0.0],
         "move": 3.0, "hold": 1.0},
        {"phase": "grasp", "frame": "object", "left": [0.0, -0.15, 0.0], "right": [0.0, 0.15, 0.0],
         "move": 2.0, "hold": 1.5},
        {"phase": "lift", "raise": 0.08, "move": 5.0, "hold": 1.0},
        {"phase": "lift", "left": [0.20, -0.20, up], "right": [0.20, 0.20, up], "move": 5.0, "feedforward": True},
        {"phase": "hold", "hold": 2.0},
    ]


def box_fits(cell: ChartCell, box: Sequence[float] = CHART_BOX, front_x: float | None = None) -> bool:
    """Whether the box stands clear of the support: its near face beyond the plate's rim (the
    cell's radius [m]), or beyond ``front_x`` [m], the soles' front edge of a robot on its feet
    (whose cells carry an unused plate radius)."""
    edge = cell.radius if front_x is None else front_x
    return cell.x - box[0] / 2 >= edge - 1e-9


def shifted_tasks(tasks: Sequence[TaskSpec], dz: float) -> list[dict[str, Any]]:
    """A robot's own pick-up task list for a box ``dz`` [m] higher than its scenario's: world-frame
    palm targets (and circle centres) move up by ``dz``; object-frame ones move with the box."""
    out = []
    for task in tasks:
        if task.frame == "world":
            changes: dict[str, Any] = {}
            for side in ("left", "right"):
                p = task.target(side)
                if p is not None:
                    changes[side] = (float(p[0]), float(p[1]), round(float(p[2]) + dz, 6))
            if task.circle is not None:
                changes["circle"] = dataclasses.replace(task.circle, z=round(float(task.circle.z) + dz, 6))
            task = dataclasses.replace(task, **changes)
        out.append(task.to_dict())
    return out


@dataclass(frozen=True)
class RobotPickup:
    """What a robot is charted and benchmarked from (see the module docstring)."""

    scenario: str
    changes: Mapping[str, Any]  #: the changes naming the robot (``robot.spec``), if its scenario does not
    box: tuple[float, float, float]  #: the scenario's box [m]
    x: float  #: the scenario's box centre x [m]
    z: float  #: the scenario's box centre height [m]
    radius: float  #: the scenario's plate radius [m]
    tasks: tuple[TaskSpec, ...]  #: the scenario's task list
    robot_mass: float  #: m_rob [kg]


def robot_pickup(robot: str, scenario: str | None = None) -> RobotPickup:
    """The pick-up ``robot`` (a shipped profile name or a mapping YAML) is charted from: ``scenario``
    with ``robot.spec`` where one is given, else the robot's own (``pickup_NAME`` if shipped, else
    ``pickup`` with ``robot.spec``, which takes the mapping's ``pickup:`` or the suggested one)."""
    from heavylift.core.model import nominal_robot_mass
    from heavylift.scenario.load import shipped_scenarios

    own = f"pickup_{robot}"
    changes: Mapping[str, Any] = MappingProxyType({"robot.spec": robot})
    if scenario is None:
        scenario, changes = (own, MappingProxyType({})) if own in shipped_scenarios() else ("pickup", changes)
    config = load_scenario(scenario, changes)
    obj = config.object
    return RobotPickup(scenario, changes, tuple(float(v) for v in obj.size), float(obj.x),  # type: ignore[arg-type]
                       float(obj.z), float(config.plate.radius), config.tasks,
                       nominal_robot_mass(config.robot.model, config.robot.spec))


def probe_overrides(cell: ChartCell, mass: float, box: Sequence[float] = CHART_BOX,
                    pickup: RobotPickup | None = None) -> dict[str, Any]:
    """The scenario overrides of one probe: a box of ``mass`` [kg] at the cell (with ``pickup``:
    that robot's own task list, moved with the box; else Table 1's, :func:`chart_tasks`)."""
    tasks = chart_tasks(cell.z) if pickup is None else shifted_tasks(pickup.tasks, cell.z - pickup.z)
    return {
        "planner.kind": cell.planner,
        "controller.kind": cell.controller,
        "plate.radius": cell.radius,
        "object.present": True,
        "object.x": cell.x,
        "object.y": 0.0,
        "object.z": cell.z,
        "object.size": [float(v) for v in box],
        "object.mass": float(mass),
        "tasks": tasks,
        # the chart maps what each planner itself can balance: the safety layer (heavylift.core.safety)
        # would refuse or abort the heavy probes before they tip
        "safety.enabled": False,
    }


def failure_mode(summary: Mapping[str, Any]) -> str:
    """Why a probe failed: the plate tipped (or rocked), the arms ran out of torque, the box slipped
    out, or it never came up."""
    if summary.get("tipped") or summary.get("stopped_early"):
        return TIPPED
    if summary.get("rocked"):
        return ROCKED
    if float(summary.get("torque_limit_ticks_pct") or 0.0) > TORQUE_SHARE_PCT:
        return TORQUE
    if not summary.get("held_at_end", True):
        return DROPPED
    return NOT_LIFTED


def fail_reason(summary: Mapping[str, Any]) -> str:
    """One line on why a probe failed: the summary's ``reason`` (else the failure mode), with the
    share of ticks that had a command at a torque limit and the least ZMP margin [m]."""
    text = str(summary.get("reason") or failure_mode(summary))
    share = summary.get("torque_limit_ticks_pct")
    if share is not None and math.isfinite(float(share)):
        text += f"; torque at a limit {float(share):.1f} % of ticks"
    margin = summary.get("zmp_margin_min_m")
    if margin is not None and math.isfinite(float(margin)):
        text += f"; least ZMP margin {float(margin):.3f} m"
    return text


@dataclass
class CellResult:
    """The outcome of one cell's bisection."""

    mass_max_kg: float  # largest mass lifted [kg] (0: not even ``resolution``)
    mass_fail_kg: float  # smallest mass seen to fail [kg] (nan: none failed up to mass_max)
    limited_by: str  # why mass_fail_kg failed
    runs: int
    probes: str  # "mass:outcome" of each probe, in order
    zmp_margin_at_max_m: float  # least ZMP margin of the run at mass_max_kg [m]
    reason: str = ""  # the summary's ``reason`` at mass_fail_kg, and its share of ticks at a torque limit


def largest_mass(lift: Callable[[float], dict[str, Any]], mass_max: float = DEFAULT_MASS_MAX,
                 resolution: float = DEFAULT_RESOLUTION) -> CellResult:
    """Bisect the largest mass [kg] for which ``lift(mass)["success"]`` holds, to ``resolution``.

    ``lift(mass)`` returns a run summary. The probes bisect [0, mass_max], so they fall on round
    masses (32, 16, 48, ... for 64 kg), after a first probe at ``resolution`` that settles the
    cells where nothing can be lifted in one run.
    """
    if not resolution > 0 or not mass_max > resolution:
        raise ConfigError(f"chart: need 0 < resolution < mass_max, got {resolution} and {mass_max}")
    log: list[str] = []
    best: dict[str, Any] = {}
    failed_at: dict[float, str] = {}

    def probe(mass: float) -> str:
        summary = lift(mass)
        # balance is a limit once the plate's rim leaves the floor (rocked), before it tips over
        outcome = "ok" if summary["success"] and not summary.get("rocked") else failure_mode(summary)
        log.append(f"{mass:g}:{outcome}")
        if outcome == "ok":
            best.clear()
            best.update(summary)
        else:
            failed_at[mass] = fail_reason(summary)
        return outcome

    first = probe(resolution)
    if first != "ok":
        return CellResult(0.0, resolution, first, 1, " ".join(log), math.nan, failed_at[resolution])
    left, right = 0.0, mass_max  # left: liftable; right: failed, or the ceiling never probed
    right_outcome = NONE_FOUND
    while right - left > resolution:
        mid = (left + right) / 2
        if mid <= resolution:  # known liftable from the first probe
            left = mid
            continue
        outcome = probe(mid)
        if outcome == "ok":
            left = mid
        else:
            right, right_outcome = mid, outcome
    failed = right_outcome != NONE_FOUND
    return CellResult(max(left, resolution), right if failed else math.nan, right_outcome, len(log),
                      " ".join(log), float(best.get("zmp_margin_min_m", math.nan)),
                      failed_at.get(right, "") if failed else "")


@dataclass(frozen=True)
class CellJob:
    """What a worker needs to chart one cell (picklable, no files needed on the worker)."""

    cell: ChartCell
    scenario_config: Scenario  # the base scenario resolved at mass = resolution
    base: dict[str, Any]
    box: tuple[float, ...]  # the box's size (x, y, z) [m]
    mass_max: float
    resolution: float
    robot_mass: float = math.nan  #: m_rob [kg], for the payload ratio


def _config_for(job: CellJob, mass: float) -> Scenario:
    return job.scenario_config.with_changes(object={"mass": float(mass)})


def chart_cell(job: CellJob) -> tuple[dict[str, Any], dict[str, Any]]:
    """Bisect one cell (run in a worker): (its results row, its timings)."""
    from heavylift.sim.factories import support_of

    start = time.perf_counter()
    region = support_of(job.scenario_config)
    if not box_fits(job.cell, job.box, None if region.kind == "plate" else region.front_edge_x):
        result = CellResult(math.nan, math.nan, NO_ROOM, 0, "", math.nan)
    else:
        result = largest_mass(lambda m: run_config(_config_for(job, m))[0], job.mass_max, job.resolution)
    row = asdict(result)
    row["payload_ratio"] = result.mass_max_kg / job.robot_mass  # largest payload over m_rob [-]
    return row, {"wall_time_s": time.perf_counter() - start}


def chart_cells(xs: Sequence[float], zs: Sequence[float], planners: Sequence[str] = CHART_PLANNERS,
                radii: Sequence[float] = (0.25,),
                controllers: Sequence[str] = (DEFAULT_CONTROLLER,)) -> list[ChartCell]:
    """Every (planner, controller, radius, z, x) of the chart, in that nesting order."""
    return [ChartCell(p, float(r), float(x), float(z), c)
            for p in planners for c in controllers for r in radii for z in zs for x in xs]


def chart_jobs(cells: Sequence[ChartCell], scenario: str = "pickup", base: dict[str, Any] | None = None,
               box: Sequence[float] = CHART_BOX, mass_max: float = DEFAULT_MASS_MAX,
               resolution: float = DEFAULT_RESOLUTION, robot: str = "", robot_scenario: str | None = None) -> list[Job]:
    """The engine's jobs, every cell's scenario resolved and checked before anything runs
    (``robot``: chart that robot from its own pick-up, or from ``robot_scenario`` with its
    ``robot.spec``, :func:`robot_pickup`)."""
    from heavylift.core.model import nominal_robot_mass

    base = dict(base or {})
    pickup = robot_pickup(robot, robot_scenario) if robot else None
    if pickup is not None:
        scenario = pickup.scenario
        base.update(pickup.changes)
        box = pickup.box if box is CHART_BOX else box
    if not resolution > 0 or not mass_max > resolution:
        raise ConfigError(f"chart: need 0 < --resolution < --mass-max, got {resolution} and {mass_max}")
    if "object.size" in base:  # the one probe key a user may choose: checked as --set checks it
        try:
            load_scenario(scenario, {"object.size": base["object.size"]})
        except ConfigError as err:
            raise ConfigError(f"chart: {err}") from None
    box = base.pop("object.size", box)
    own = sorted(set(base) & set(probe_overrides(ChartCell("bpb", 0.25, 0.6, 0.2), 1.0)))
    if own:
        raise ConfigError(f"chart: --set {own[0]}: the chart sets this key itself (see --x, --z, --planners, --radii, "
                          "--controllers)")
    jobs = []
    box_t = tuple(float(v) for v in box)
    for cell in cells:
        overrides = {**base, **probe_overrides(cell, resolution, box_t, pickup)}
        try:
            config = load_scenario(scenario, overrides)
        except ConfigError as err:
            raise ConfigError(f"chart cell x={cell.x:g} z={cell.z:g} planner={cell.planner} "
                              f"controller={cell.controller} radius={cell.radius:g}: {err}") from None
        identity: dict[str, Any] = {"planner": cell.planner, "plate.radius": cell.radius, "object.x": cell.x,
                                    "object.z": cell.z, "box": list(box_t), "mass_max": mass_max,
                                    "resolution": resolution, "base": sorted(base.items())}
        columns: dict[str, Any] = {"planner": cell.planner, "plate.radius": cell.radius, "object.x": cell.x,
                                   "object.z": cell.z}
        # eq. 8's cells keep the ids and columns they had before the QP (resume)
        if cell.controller != DEFAULT_CONTROLLER:
            identity["controller"] = columns["controller"] = cell.controller
        m_rob = nominal_robot_mass(config.robot.model, config.robot.spec)
        jobs.append(Job(point_id(identity), columns,
                        CellJob(cell, config, base, box_t, mass_max, resolution, m_rob)))
    return jobs


def load_chart(cells: Sequence[ChartCell], out_dir: str | Path, backend: Backend | None = None,
               scenario: str = "pickup", base: dict[str, Any] | None = None, box: Sequence[float] = CHART_BOX,
               mass_max: float = DEFAULT_MASS_MAX, resolution: float = DEFAULT_RESOLUTION,
               resume: bool = False, progress: bool = True, robot: str = "",
               robot_scenario: str | None = None) -> list[dict[str, str]]:
    """Chart ``cells`` into ``out_dir/chart.csv`` (one row per cell, resumable); returns its rows."""
    out_dir = Path(out_dir)
    jobs = chart_jobs(cells, scenario, base, box, mass_max, resolution, robot, robot_scenario)
    if len({job.id for job in jobs}) != len(jobs):  # before the folder is made, not in run_jobs after it
        raise ConfigError("chart: two cells are the same place (a value repeated in x, z, planners, controllers "
                          "or radii)")
    meta = {"chart_scenario": str(scenario), "base": sorted((k, str(v)) for k, v in (base or {}).items()),
            "box": list(box), "mass_max": mass_max, "resolution": resolution}
    if robot:
        meta["robot"] = robot
        if robot_scenario is not None:
            meta["chart_scenario"] = str(robot_scenario)
    check_output_dir(out_dir, "chart")
    with claimed(out_dir):  # one chart a folder: a second one at once is refused, not interleaved
        prepare_out_dir(out_dir, meta, resume, CHART_FILE, kind="chart")
        owned = backend is None
        backend = backend or ProcessBackend()
        try:
            # not strict: a chart folder keeps every cell it ever charted, so a finer grid resumed
            # into it runs only the cells it lacks
            return run_jobs(jobs, chart_cell, out_dir, backend, resume, progress, desc="chart",
                            results_file=CHART_FILE, strict=False)
        finally:
            if owned:
                backend.close()
