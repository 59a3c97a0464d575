"""Where a QP tick goes (issue 18), part by part, at ``heavylift bench``'s mid-lift state.

    uv run python benchmarks/qp_tick_parts.py [--robot NAME] [--rounds 8] [--calls 300]

The loop is brought to the state ``heavylift bench`` times (t = 12 s, the box in the palms);
then, as bench does, ``controller.step`` is called again and again on that tick's encoders and
F/T reading. Two views of each part, rounds interleaved (the machine is shared):

* alone: the part called by itself ``--calls`` times in a row (warm caches: its own cost);
* in the tick: the whole ``step`` minus ``step`` with that part replaced by its last result
  (what the tick would save without it: the part's cost with the caches the rest of the tick
  leaves, usually more than alone).

Printed: per part the lowest and the median of the round medians [µs] (the lowest is the least
disturbed by the machine's other jobs; medians drift with its load).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from typing import Any

import numpy as np

from heavylift.core.qp_controller import QpController
from heavylift.scenario.load import load_scenario
from heavylift.studies.benchmark import STATE_TIME_S, bench_plant
from heavylift.studies.chart import robot_pickup


def _median_us(fn: Callable[[], Any], calls: int) -> float:
    clock = time.perf_counter_ns
    times = np.empty(calls)
    for i in range(calls):
        t0 = clock()
        fn()
        times[i] = clock() - t0
    return float(np.median(times)) / 1e3


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="kist19")
    parser.add_argument("--rounds", type=int, default=8)
    parser.add_argument("--calls", type=int, default=300)
    args = parser.parse_args(argv)
    pickup = robot_pickup(args.robot)
    config = load_scenario(pickup.scenario, [*pickup.overrides, "controller.kind=qp"])
    dt = config.simulation.timestep
    _, _, _, parts, robot = bench_plant(config, 10)
    loop = parts.loop
    for k in range(int(round(STATE_TIME_S / dt))):
        i = loop.step(robot, k * dt)
        robot.observe(loop.log, i)
        robot.wait_for_next_tick()
    c = loop.controller
    assert isinstance(c, QpController)
    targets = loop._targets
    q, qdot = (a.copy() for a in robot.read_encoders())
    fz = float(robot.read_wrench()[2])
    eps = loop.epsilon(STATE_TIME_S)

    def step() -> None:
        c.step(q, qdot, fz, targets, eps)

    step()
    model, dyn, solver, load = c.robot, c.dynamics, c.solver, c.load_estimator
    x = solver.solve(c.H, c.f, c.A, c.lower, c.upper)
    assert x is not None
    x = x.copy()
    alone: dict[str, Callable[[], Any]] = {
        "step (the whole QP tick)": step,
        "eq. 8's half (references)": lambda: c.references(q, qdot, fz, targets, eps),
        "  RobotModel.update": lambda: model.update(q, qdot),
        "  load estimator": (lambda: load.update(q, qdot, c.ft_wrench, model_current=True)) if load else step,
        "assembly (assemble)": lambda: c.assemble(targets, eps),
        "  M, h (FixedBaseDynamics.update)": lambda: dyn.update(qdot),
        "daqp call (QpSolver.solve)": lambda: solver.solve(c.H, c.f, c.A, c.lower, c.upper),
        "eq. 8's torques (jt's second half; not on a solved QP tick)":
            lambda: c.spring_torques(q, qdot, c.tau_unsaturated, c.tau_fallback),
    }
    real = {"refs": c.references, "dyn": dyn.update, "fill": c._fill_qp, "solve": solver.solve}
    skips: dict[str, dict[str, Callable[..., Any]]] = {
        "eq. 8's half (references)": {"refs": lambda *a: None},
        "  M, h (FixedBaseDynamics.update)": {"dyn": lambda *a: None},
        "  compiled assembly call (fill_qp_packed)": {"fill": lambda *a: 1.0},
        "daqp call (QpSolver.solve)": {"solve": lambda *a: x},
        "all four": {"refs": lambda *a: None, "dyn": lambda *a: None, "fill": lambda *a: 1.0,
                     "solve": lambda *a: x},
    }

    def patch(which: dict[str, Callable[..., Any]]) -> None:
        fns = {**real, **which}
        c.references, dyn.update, c._fill_qp, solver.solve = fns["refs"], fns["dyn"], fns["fill"], fns["solve"]

    res_alone: dict[str, list[float]] = {k: [] for k in alone}
    res_skip: dict[str, list[float]] = {k: [] for k in skips}
    whole: list[float] = []
    load_before = os.getloadavg()
    for _ in range(args.rounds):
        for name, fn in alone.items():
            res_alone[name].append(_median_us(fn, args.calls))
        patch({})
        whole.append(_median_us(step, args.calls))
        for name, which in skips.items():
            patch(which)
            res_skip[name].append(whole[-1] - _median_us(step, args.calls))
        patch({})
    print(f"{args.robot} (qp), {args.rounds} rounds of {args.calls} calls from t = {STATE_TIME_S} s; "
          f"load average {load_before[0]:.2f} -> {os.getloadavg()[0]:.2f}")
    print("| part | alone, lowest / median [µs] | in the tick (step without it), lowest / median [µs] |")
    print("|---|---|---|")
    for name in dict.fromkeys([*alone, *skips]):
        a = f"{min(res_alone[name]):.1f} / {np.median(res_alone[name]):.1f}" if name in res_alone else ""
        # in the tick: the saving of the round with the fastest whole step, and the median saving
        s = res_skip.get(name)
        b = f"{s[int(np.argmin(whole))]:.1f} / {np.median(s):.1f}" if s else ""
        print(f"| {name} | {a} | {b} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
