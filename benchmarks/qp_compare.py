"""jt vs qp (issue 18): one run's summary plus the reaching-phase errors and the controller tick.

    uv run python benchmarks/qp_compare.py SCENARIO jt|qp [--robot NAME|FILE.yaml] [KEY=VALUE ...]

SCENARIO is a shipped scenario or YAML file, or one of the robot-relative names

- ``table1``: the Table 1 pick-up: ``pickup``, with ``--robot`` the robot's own (``pickup_NAME``
  if shipped, as ``heavylift compare --robot``);
- ``quick``: the quick lift: ``pickup_quick``; with ``--robot`` (not kist19) the robot's own
  pick-up done as pickup_quick does Table 1's: the first lift segment (the straight raise) in
  1 s with eps of eq. 8 at 1 from its start, ramped in 0.1 s (``controller.feedforward_ramp_s``);
- ``circle``: ``circle``; with ``--robot`` the robot's own (``circle_NAME`` if shipped, else the
  circle scenario on that robot, ``robot.spec``).

Prints JSON: the summary keys of the README's QP table (``summary.json``'s, as ``heavylift run``
writes them: the palm (3D, plant) and CoM x errors RMS over the ``approach`` phase [m], mean Στ²
over the run and the hold [N²m²], the median/p99 of every controller ``step`` call of the run
[µs], :mod:`heavylift.analysis.controller_metrics`), the load average, and the scenario and
overrides it ran (``ran``), so ``heavylift run`` can repeat it.
"""
import argparse
import json
import os

from heavylift.analysis.metrics import summarize
from heavylift.cli.commands.run import robot_scenario
from heavylift.scenario.load import load_scenario
from heavylift.sim import runner as S
from heavylift.scenario.changes import Change, parse_sets


def resolve(name: str, robot: str | None) -> tuple[str, list[Change]]:
    """The scenario and changes of a (robot-relative) scenario name."""
    own_robot = robot not in (None, "kist19")
    if name == "table1":
        scenario, extra = robot_scenario("pickup", robot if own_robot else None)
        return scenario, list(extra)
    if name == "quick":
        if not own_robot:
            return "pickup_quick", []
        scenario, extra = robot_scenario("pickup", robot)
        tasks = [t.to_dict() for t in load_scenario(scenario, extra).tasks]
        first = next(i for i, t in enumerate(tasks) if t["phase"] == "lift")
        tasks[first] = {**tasks[first], "move": 1.0, "feedforward": True}
        return scenario, [*extra, Change("tasks", tasks), Change("controller.feedforward_ramp_s", 0.1)]
    scenario, extra = robot_scenario(name, robot if own_robot else None)
    return scenario, list(extra)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("kind", choices=("jt", "qp"))
    p.add_argument("--robot", default=None)
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_args()
    scen, extra = resolve(args.scenario, args.robot)
    extra = [*extra, Change("controller.kind", args.kind), *parse_sets(args.overrides)]
    s = summarize(S.run_scenario(load_scenario(scen, extra)))
    out = {k: s.get(k) for k in ["success", "reason", "zmp_margin_min_m", "object_slip_m", "object_lift_m",
           "object_target_error_m", "max_plate_tilt_deg", "max_base_tilt_deg", "controller", "qp_solver",
           "qp_solve_failures", "qp_solve_us", "torque_limit_ticks_pct", "tau2_mean_Nm2", "tau2_near_Nm2",
           "tau2_far_Nm2", "track_err_rms_m", "com_err_rms_m", "tau2_mean_run_Nm2", "tau2_mean_hold_Nm2",
           "reach_palm_err_rms_m", "reach_com_x_err_rms_m", "controller_tick_us", "wall_time_s"]}
    out["load_average_1min"] = os.getloadavg()[0]
    out["ran"] = {"scenario": scen, "overrides": extra}
    print(json.dumps(out, indent=1, default=str))


if __name__ == "__main__":
    main()
