"""Planner tuning: the BPB parameters that consume the least torque while keeping a ZMP margin.

The search is over s_x [m], k_x [m], u_x [m] (eq. 1) and the smoothing time constant tau [s]
(eq. 6). A trial runs every pick-up of a set (:data:`DEFAULT_PICKUPS`: the paper's Table 1 and
two variants) and scores

* the consumed torque: the mean over the pick-ups of the run's mean Στ² [N²·m²], to minimise;
* the constraint: every pick-up succeeds and its least F/T ZMP margin inside the plate
  (``zmp_margin_min_m``) is at least ``min_margin`` [m] (2 cm).

The search is a plain one: trial 0 is the paper's defaults, then ``trials`` uniform draws in
the box :data:`DEFAULT_SPACE`, then ``refine`` draws in a box of half the size centred on the
best feasible trial so far. Why not Optuna: four parameters, a budget of a few dozen trials
(each trial is several full pick-ups), and a constraint that is checked after the fact; at that
budget a model-based sampler has little to learn from, while independent draws run all at once
on every worker (or Ray node) through the sweep engine, inherit its resumable results table, and
need no extra dependency. Every (trial, pick-up) run is a row of ``DIR/results.csv``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import SCHEMA
from heavylift.exceptions import ConfigError
from heavylift.io.outputs import check_output_dir, claimed, write_atomically
from heavylift.studies.append_table import Job
from heavylift.studies.executor import Backend, ProcessBackend, prepare_out_dir, run_jobs
from heavylift.studies.sweep import run_config
from heavylift.studies.sweep_spec import SweepError, point_id

PARAMETERS = ("s_x", "k_x", "u_x", "tau")

DEFAULT_SPACE: dict[str, tuple[float, float]] = {
    "s_x": (0.35, 0.80),
    "k_x": (0.05, 0.30),
    "u_x": (0.10, 0.25),
    "tau": (0.10, 1.50),
}
"""Search box of each parameter [m, m, m, s]: u_x at most the 0.25 m plate radius."""

PAPER_DEFAULTS: dict[str, float] = {
    name: float(SCHEMA["plate"]["radius"].default if name == "u_x" else SCHEMA["planner"][name].default)
    for name in PARAMETERS
}
"""The seed's Fig. 2 values (s_x 0.56, k_x 0.14, u_x 0.25: the plate radius, the paper's bound; the
schema's own u_x default follows the plate less planner.margin) and our default tau (0.5 s)."""

DEFAULT_PICKUPS: tuple[dict[str, Any], ...] = (
    {},  # Table 1: 20 kg at x 0.60, z 0.20
    {"object.mass": 10.0, "object.x": 0.45},  # lighter and nearer
    {"object.mass": 25.0, "object.x": 0.55},  # heavier
)
"""The pick-ups every trial runs: changes to the ``pickup`` scenario (dotted keys to values)."""

MIN_MARGIN = 0.02
"""Least ZMP margin inside the plate a trial must keep in every pick-up [m]."""


@dataclass
class Trial:
    """One parameter set and what its pick-ups gave."""

    index: int
    round: int
    params: dict[str, float]
    torque: float = math.nan  # mean over the pick-ups of mean Στ² [N²·m²]
    margin: float = math.nan  # least ZMP margin over the pick-ups [m]
    success: bool = False
    per_pickup: list[dict[str, Any]] = field(default_factory=list)

    def feasible(self, min_margin: float) -> bool:
        return self.success and self.margin >= min_margin


def draw_trials(space: dict[str, tuple[float, float]], n: int, rng: np.random.Generator, start: int,
                round_: int) -> list[Trial]:
    """``n`` uniform draws in ``space`` (values rounded to 0.1 mm or 0.1 ms)."""
    return [Trial(start + i, round_, {k: round(float(rng.uniform(*space[k])), 4) for k in PARAMETERS})
            for i in range(n)]


def shrink(space: dict[str, tuple[float, float]], centre: dict[str, float],
           factor: float = 0.5) -> dict[str, tuple[float, float]]:
    """A box ``factor`` times the size of ``space``, centred on ``centre``, kept inside ``space``."""
    out = {}
    for k, (lo, hi) in space.items():
        half = (hi - lo) * factor / 2
        a = min(max(centre[k] - half, lo), hi - 2 * half)
        out[k] = (a, a + 2 * half)
    return out


@dataclass(frozen=True)
class RobotTuning:
    """What ``heavylift tune --robot`` searches on another robot: its own pick-up (the mapping's
    ``pickup:`` section or the suggested one), a box about that pick-up's own planner values, which
    are trial 0 (in place of the paper's)."""

    scenario: str
    pickups: tuple[dict[str, Any], ...]
    space: dict[str, tuple[float, float]]
    baseline: dict[str, float]


def robot_tuning(robot: str) -> RobotTuning:
    """:class:`RobotTuning` of a profile name or mapping YAML: s_x over 0.6-1.4 and k_x over 0.1-0.5
    times the box's x, u_x over 0.3-1 times the support's front edge, tau as the default box."""
    from heavylift.sim.factories import support_of
    from heavylift.studies.chart import robot_pickup

    pickup = robot_pickup(robot)
    config = load_scenario(pickup.scenario, pickup.changes)
    p = config.planner
    front = support_of(config).front_edge_x
    x = float(config.object.x)
    space = {"s_x": (0.6 * x, 1.4 * x), "k_x": (0.1 * x, 0.5 * x), "u_x": (0.3 * front, front),
             "tau": DEFAULT_SPACE["tau"]}
    space = {k: (round(lo, 4), round(hi, 4)) for k, (lo, hi) in space.items()}
    pickups = (dict(pickup.changes),)
    assert p.u_x is not None  # resolved by load_scenario
    baseline = {"s_x": float(p.s_x), "k_x": float(p.k_x), "u_x": float(p.u_x), "tau": float(p.tau)}
    return RobotTuning(pickup.scenario, pickups, space, baseline)


def check_space(space: dict[str, tuple[float, float]], scenario: str = "pickup",
                pickup: dict[str, Any] | None = None) -> None:
    for k in PARAMETERS:
        if k not in space:
            raise ConfigError(f"tune: the search box lacks {k}")
        lo, hi = space[k]
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise ConfigError(f"tune: --range {k}={lo}:{hi}: needs lo < hi")
        for end in (lo, hi):
            try:
                load_scenario(scenario, {**(pickup or {}), f"planner.{k}": end})
            except ConfigError as err:
                raise ConfigError(f"tune: --range {k}: {end} is not a valid planner.{k} ({err})") from None
    unknown = sorted(set(space) - set(PARAMETERS))
    if unknown:
        raise ConfigError(f"tune: unknown parameter {unknown[0]!r} (known: {', '.join(PARAMETERS)})")


def _jobs(trials: Sequence[Trial], scenario: str, pickups: Sequence[dict[str, Any]]) -> list[Job]:
    jobs = []
    for trial in trials:
        for p, pickup in enumerate(pickups):
            overrides = {**pickup, "planner.kind": "bpb", **{f"planner.{k}": v for k, v in trial.params.items()}}
            try:
                config = load_scenario(scenario, overrides)
            except ConfigError as err:
                raise ConfigError(f"tune: pick-up {p} ({pickup}): {err}") from None
            columns = {"trial": trial.index, "round": trial.round, "pickup": p, **trial.params}
            jobs.append(Job(point_id({"scenario": scenario, **overrides}), columns, config))
    return jobs


def _score(trials: Sequence[Trial], rows: Sequence[dict[str, str]], pickups: int) -> None:
    by_trial: dict[int, list[dict[str, str]]] = {}
    for row in rows:
        by_trial.setdefault(int(row["trial"]), []).append(row)
    for trial in trials:
        mine = sorted(by_trial.get(trial.index, []), key=lambda r: int(r["pickup"]))
        if len(mine) != pickups:
            raise SweepError(f"tune: trial {trial.index} has {len(mine)} of {pickups} pick-ups")
        trial.per_pickup = [{"pickup": int(r["pickup"]), "success": r["success"] == "True",
                             "torque_sq_mean": float(r["torque_sq_mean"]),
                             "zmp_margin_min_m": float(r["zmp_margin_min_m"])} for r in mine]
        trial.torque = float(np.mean([r["torque_sq_mean"] for r in trial.per_pickup]))
        trial.margin = float(min(r["zmp_margin_min_m"] for r in trial.per_pickup))
        trial.success = all(r["success"] for r in trial.per_pickup)


def best_trial(trials: Sequence[Trial], min_margin: float) -> Trial | None:
    """The feasible trial of least consumed torque (the first of equals), or None."""
    feasible = [t for t in trials if t.feasible(min_margin)]
    return min(feasible, key=lambda t: (t.torque, t.index)) if feasible else None


@dataclass
class TuneResult:
    defaults: Trial
    best: Trial | None
    trials: list[Trial]
    min_margin: float
    pickups: list[dict[str, Any]]

    def to_json(self) -> dict[str, Any]:
        def trial(t: Trial | None) -> Any:
            if t is None:
                return None
            return {"trial": t.index, "round": t.round, "params": t.params, "torque_sq_mean": t.torque,
                    "zmp_margin_min_m": t.margin, "success": t.success,
                    "feasible": t.feasible(self.min_margin), "per_pickup": t.per_pickup}
        return {"min_margin_m": self.min_margin, "pickups": self.pickups, "defaults": trial(self.defaults),
                "best": trial(self.best), "trials": [trial(t) for t in self.trials]}


def tune(out_dir: str | Path, backend: Backend | None = None, trials: int = 16, refine: int = 8, seed: int = 0,
         scenario: str = "pickup", pickups: Sequence[dict[str, Any]] = DEFAULT_PICKUPS,
         space: dict[str, tuple[float, float]] | None = None, min_margin: float = MIN_MARGIN,
         resume: bool = False, progress: bool = True, baseline: dict[str, float] | None = None) -> TuneResult:
    """Search the BPB parameters (see the module docstring); writes ``out_dir/tune.json``.

    ``baseline``: trial 0's parameters (default the paper's, :data:`PAPER_DEFAULTS`)."""
    out_dir = Path(out_dir)
    space = dict(space or DEFAULT_SPACE)
    check_space(space, scenario, pickups[0] if pickups else None)
    if trials < 0 or refine < 0:
        raise ConfigError(f"tune: --trials and --refine must be >= 0, got {trials} and {refine}")
    if not pickups:
        raise ConfigError("tune: needs at least one pick-up")
    rng = np.random.default_rng(seed)
    first = [Trial(0, 0, dict(baseline or PAPER_DEFAULTS)), *draw_trials(space, trials, rng, 1, 1)]
    _jobs(first, scenario, pickups)  # every pick-up's config is checked before anything runs
    meta = {"tune_scenario": scenario, "pickups": [sorted((k, str(v)) for k, v in p.items()) for p in pickups],
            "space": {k: list(v) for k, v in space.items()}, "seed": seed, "min_margin": min_margin}
    check_output_dir(out_dir, "tune")
    with claimed(out_dir):  # one search a folder: a second one at once is refused, not interleaved
        prepare_out_dir(out_dir, meta, resume, kind="tune")
        owned = backend is None
        backend = backend or ProcessBackend()
        try:
            rows = run_jobs(_jobs(first, scenario, pickups), run_config, out_dir, backend, resume, progress,
                            desc="tune", strict=False)
            _score(first, rows, len(pickups))
            everything = list(first)
            if refine:
                centre = best_trial(first, min_margin) or max(first, key=lambda t: (t.success, t.margin))
                second = draw_trials(shrink(space, centre.params), refine, rng, len(first), 2)
                everything += second
                rows = run_jobs(_jobs(everything, scenario, pickups), run_config, out_dir, backend, True, progress,
                                desc="tune (refine)")
                _score(everything, rows, len(pickups))
        finally:
            if owned:
                backend.close()
        result = TuneResult(everything[0], best_trial(everything, min_margin), everything, min_margin, list(pickups))
        write_atomically(out_dir / "tune.json", json.dumps(result.to_json(), indent=2) + "\n")
        return result


def report(result: TuneResult) -> str:
    """The best trial against the paper's defaults, as a plain-text table."""
    columns = [("paper defaults" if result.defaults.params == PAPER_DEFAULTS else "its pick-up's", result.defaults)]
    if result.best is not None:
        columns.append((f"best (trial {result.best.index})", result.best))
    lines = [f"{'':<28}" + "".join(f"{name:>22}" for name, _ in columns)]
    for k, unit in zip(PARAMETERS, ("m", "m", "m", "s")):
        lines.append(f"{k + ' [' + unit + ']':<28}" + "".join(f"{t.params[k]:>22.4f}" for _, t in columns))
    lines.append(f"{'mean Στ² [N²m²]':<28}" + "".join(f"{t.torque:>22.0f}" for _, t in columns))
    lines.append(f"{'least ZMP margin [m]':<28}" + "".join(f"{t.margin:>22.4f}" for _, t in columns))
    lines.append(f"{'all pick-ups succeed':<28}" + "".join(f"{t.success!s:>22}" for _, t in columns))
    lines.append(f"{'feasible (margin >= ' + format(result.min_margin, 'g') + ' m)':<28}"
                 + "".join(f"{t.feasible(result.min_margin)!s:>22}" for _, t in columns))
    if result.best is None:
        lines.append(f"no trial of {len(result.trials)} kept a ZMP margin of {result.min_margin} m in every pick-up")
    elif result.defaults.torque > 0:
        change = 100 * (result.best.torque / result.defaults.torque - 1)
        lines.append(f"consumed torque of the best against the defaults: {change:+.1f} %")
    return "\n".join(lines)
