"""Where a QP tick goes (issue 18), part by part, at ``heavylift bench``'s mid-lift state.

    uv run python benchmarks/qp_tick_parts.py [--robot NAME] [--rounds 8] [--calls 300]

The loop is brought to the state ``heavylift bench`` times (t = 12 s, the box in the palms);
then, as bench does, ``controller.step`` is called again and again on that tick's encoders and
F/T reading. Two views of each part, rounds interleaved (the machine is shared):

* alone: the part called by itself ``--calls`` times in a row (warm caches: its own cost);
* inside the tick: the same calls wrapped with a clock inside the real ``step`` (the part's
  cost with the caches the rest of the tick leaves, usually more than alone; the whole step
  then includes the wrappers, ``clock wrapper, empty`` is one of them).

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

from heavylift.core.control.qp.controller import QpController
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
    config = load_scenario(pickup.scenario, {**pickup.changes, "controller.kind": "qp"})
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
    # in the tick: the same parts wrapped with a clock, inside the real step
    spent: dict[str, int] = {}
    clock = time.perf_counter_ns

    def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        def wrapper(*a: Any, **kw: Any) -> Any:
            t0 = clock()
            try:
                return fn(*a, **kw)
            finally:
                spent[name] = spent.get(name, 0) + clock() - t0
        return wrapper

    real = (c.references, dyn.update, c._fill_qp, solver.solve, c._qp_torques, model.update,
            load.update if load else None, c.assemble)
    wrapped = (timed("eq. 8's half (references)", real[0]), timed("  M, h (FixedBaseDynamics.update)", real[1]),
               timed("  compiled assembly call (fill_qp)", real[2]), timed("daqp call (QpSolver.solve)", real[3]),
               timed("torques (qp_torques)", real[4]), timed("  RobotModel.update", real[5]),
               timed("  load estimator", real[6]) if load else None, timed("assembly (assemble)", real[7]))
    nothing = timed("clock wrapper, empty", lambda: None)

    def patch(fns: tuple[Any, ...]) -> None:
        c.references, dyn.update, c._fill_qp, solver.solve, c._qp_torques, model.update = fns[:6]
        if load is not None:
            load.update = fns[6]
        c.assemble = fns[7]

    res_alone: dict[str, list[float]] = {k: [] for k in alone}
    res_tick: dict[str, list[float]] = {}
    load_before = os.getloadavg()
    for _ in range(args.rounds):
        for name, fn in alone.items():
            res_alone[name].append(_median_us(fn, args.calls))
        patch(wrapped)
        per_call: dict[str, list[int]] = {}
        for _ in range(args.calls):
            spent.clear()
            t0 = clock()
            step()
            spent["step (the whole QP tick)"] = clock() - t0
            nothing()
            for name, ns in spent.items():
                per_call.setdefault(name, []).append(ns)
        patch(real)
        for name, values in per_call.items():
            res_tick.setdefault(name, []).append(float(np.median(values)) / 1e3)
    print(f"{args.robot} (qp), {args.rounds} rounds of {args.calls} calls from t = {STATE_TIME_S} s; "
          f"load average {load_before[0]:.2f} -> {os.getloadavg()[0]:.2f}")
    print("| part | alone, lowest / median [µs] | inside the tick, lowest / median [µs] |")
    print("|---|---|---|")
    for name in dict.fromkeys([*alone, *res_tick]):
        a = f"{min(res_alone[name]):.1f} / {np.median(res_alone[name]):.1f}" if name in res_alone else ""
        t = res_tick.get(name)
        b = f"{min(t):.1f} / {np.median(t):.1f}" if t else ""
        print(f"| {name} | {a} | {b} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
