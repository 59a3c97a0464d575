"""The QP tick of another checkout's controller against this one's, in one process (issue 18).

    uv run python benchmarks/qp_tick_ab.py OLD_CHECKOUT [--robot NAME] [--rounds 40]

On a shared machine two ``heavylift bench`` runs minutes apart differ by ±30 % (the jt tick,
the same code, included): too much to see a change of a few µs. Here both controllers run in
one process: ``OLD_CHECKOUT``'s ``core/control/qp/controller.py`` and ``core/control/qp/solve.py`` (e.g. a
``git worktree`` of main; the compiled kernel ``fill_qp``/``qp_torques`` is this checkout's,
which kept them) and this checkout's, each in its own plant at ``heavylift bench``'s mid-lift
state, their ``step`` timed alternately in rounds of 300 calls (the order swapped each round).
Printed: each one's median and lowest round median and the per-round difference new − old
(median and quartiles) [µs]; first, whether both reach the same state and torques, bit for bit.
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import sys
import time
from pathlib import Path
from types import ModuleType

import numpy as np

import heavylift.core.control.qp.controller as this
from heavylift.scenario.load import load_scenario
from heavylift.studies.benchmark import STATE_TIME_S, bench_plant
from heavylift.studies.chart import robot_pickup


def _load(name: str, path: Path) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="the other checkout (its src/heavylift/core is read)")
    parser.add_argument("--robot", default="kist19")
    parser.add_argument("--rounds", type=int, default=40)
    args = parser.parse_args(argv)
    core = args.old / "src" / "heavylift" / "core"
    old_solve = _load("old_qp_solve", core / "qp_solve.py")
    old = _load("old_qp_controller", core / "qp_controller.py")
    old.QpSolver = old_solve.QpSolver  # type: ignore[attr-defined]
    pickup = robot_pickup(args.robot)
    config = load_scenario(pickup.scenario, {**pickup.changes, "controller.kind": "qp"})
    dt = config.simulation.timestep
    setups = {}
    for tag, cls in (("old", old.QpController), ("new", this.QpController)):
        mine = this.QpController
        this.QpController = cls  # type: ignore[misc]  # the factory imports it from there
        try:
            _, _, _, parts, robot = bench_plant(config, 10)
        finally:
            this.QpController = mine  # type: ignore[misc]
        loop = parts.loop
        assert type(loop.controller) is cls
        for k in range(int(round(STATE_TIME_S / dt))):
            i = loop.step(robot, k * dt)
            robot.observe(loop.log, i)
            robot.wait_for_next_tick()
        q, qdot = (a.copy() for a in robot.read_encoders())
        setups[tag] = (loop.controller, q, qdot, float(robot.read_wrench()[2]), loop._targets,
                       loop.epsilon(STATE_TIME_S))
    for c, q, qdot, fz, targets, eps in setups.values():
        c.step(q, qdot, fz, targets, eps)
    (co, qo, *_), (cn, qn, *_) = setups["old"], setups["new"]
    print(f"same state: {np.array_equal(qo, qn)}, same torques: {np.array_equal(co.tau, cn.tau)}")
    res: dict[str, list[float]] = {"old": [], "new": []}
    clock = time.perf_counter_ns
    load_before = os.getloadavg()[0]
    for r in range(args.rounds):
        for tag in (("old", "new") if r % 2 == 0 else ("new", "old")):
            c, q, qdot, fz, targets, eps = setups[tag]
            times = np.empty(300)
            for j in range(300):
                t0 = clock()
                c.step(q, qdot, fz, targets, eps)
                times[j] = clock() - t0
            res[tag].append(float(np.median(times)) / 1e3)
    o, n = np.array(res["old"]), np.array(res["new"])
    d = n - o
    load_after = os.getloadavg()[0]
    print(f"{args.robot} qp tick, {args.rounds} rounds x 300 calls, load {load_before:.2f} -> {load_after:.2f}: "
          f"old median {np.median(o):.1f} lowest {o.min():.1f} | new median {np.median(n):.1f} lowest {n.min():.1f} | "
          f"new - old per round: median {np.median(d):.1f}, quartiles {np.percentile(d, 25):.1f} .. "
          f"{np.percentile(d, 75):.1f} us")
    return 0


if __name__ == "__main__":
    sys.exit(main())
