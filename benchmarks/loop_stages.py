"""Where a closed-loop tick goes, stage by stage (issue 17), from the benchmark's mid-lift state.

    uv run python benchmarks/loop_stages.py [--robot NAME] [--ticks 3000] [--set KEY=VALUE ...]

The loop is brought to the state ``heavylift bench`` times from (t = 12 s, the box in the palms),
then every stage of each tick is timed with ``perf_counter_ns`` by wrapping the objects' methods
(the same calls, in the same order: the run is the one ``heavylift bench`` times). Between rounds
of closed-loop ticks a bare ``mj_step`` of a copy of the live state is timed, so the stage costs
can be read against the physics at the same machine load. Printed: per stage, the median and
mean µs a tick and the mean as a share of the bare step; ``wrapper`` is what one wrapped call
costs with nothing inside (subtract it per call where it matters).
"""

from __future__ import annotations

import argparse
import sys
import time
from collections import defaultdict
from typing import Any, Callable

import mujoco
import numpy as np

import heavylift.sim.plant as plant
from heavylift.scenario.changes import as_mapping, parse_sets
from heavylift.scenario.load import load_scenario
from heavylift.studies.benchmark import STATE_TIME_S, bench_plant
from heavylift.studies.chart import robot_pickup

clock = time.perf_counter_ns
spent: dict[str, int] = defaultdict(int)


def timed(name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        t0 = clock()
        try:
            return fn(*args, **kwargs)
        finally:
            spent[name] += clock() - t0
    return wrapper


def wrap(obj: Any, method: str, name: str) -> None:
    """Time ``obj.method`` under ``name``: on the instance, or on its class if it has slots."""
    try:
        setattr(obj, method, timed(name, getattr(obj, method)))
    except AttributeError:
        setattr(type(obj), method, timed(name, getattr(type(obj), method)))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default=None)
    parser.add_argument("--ticks", type=int, default=3000)
    parser.add_argument("--per-round", type=int, default=100)
    parser.add_argument("--set", dest="overrides", action="append", default=[])
    args = parser.parse_args(argv)
    scenario, extra = "pickup", {}
    if args.robot:
        pickup = robot_pickup(args.robot)
        scenario, extra = pickup.scenario, dict(pickup.changes)
    config = load_scenario(scenario, {**extra, **as_mapping(parse_sets(args.overrides))})
    dt = config.simulation.timestep
    spec, scene, data, parts, robot = bench_plant(config, args.ticks + 1)
    loop = parts.loop
    log = loop.log
    ticks = int(round(STATE_TIME_S / dt))
    for k in range(ticks):
        loop.step(robot, k * dt)
        robot.observe(log, k)
        robot.wait_for_next_tick()

    ctrl, sup = loop.controller, loop.supervisor
    # the controller's parts first (their time is inside "controller"), then the loop's stages
    wrap(ctrl.robot, "update", "  model update (kinematics, Jacobians, g)")
    wrap(ctrl.estimator, "update", "  mass estimator (F_z)")
    if ctrl.load_estimator is not None:
        wrap(ctrl.load_estimator, "update", "  load estimator")
    wrap(ctrl, "step", "controller (eq. 8, total)")
    wrap(loop.sequencer, "sample", "sequencer")
    wrap(loop.sequencer, "grip_command", "sequencer")
    wrap(robot, "read_encoders", "sensors in (encoders, F/T)")
    wrap(robot, "read_wrench", "sensors in (encoders, F/T)")
    wrap(robot, "write_torques", "torques out")
    if sup is not None:
        wrap(sup, "screen", "safety screens (sensors)")
        wrap(sup, "command", "safety command (targets, eps)")
        wrap(sup, "torques", "safety torques (limits, balance, slip)")
    wrap(loop.recorder, "record", "logging (recorder)")
    wrap(robot, "observe", "ground truth (palms, plate, object)")
    wrap(plant, "floor_centre_of_pressure", "  floor CoP")
    wrap(robot, "wait_for_next_tick", "physics (mj_step2 + mj_step1, floor CoP)")
    bare_step = mujoco.mj_step  # the bare steps between the rounds: not wrapped
    wrap(mujoco, "mj_step2", "  mj_step2 + mj_step1 (in the loop)")
    wrap(mujoco, "mj_step1", "  mj_step2 + mj_step1 (in the loop)")
    step = timed("loop.step (all but ground truth and physics)", loop.step)
    nothing = timed("wrapper", lambda: None)

    per_tick: dict[str, list[int]] = defaultdict(list)
    bare: list[float] = []
    bare_data = mujoco.MjData(scene.model)
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(scene.model, kind))
    k = ticks
    while k < ticks + args.ticks:
        mujoco.mj_getState(scene.model, data, state, kind)
        mujoco.mj_setState(scene.model, bare_data, state, kind)
        mujoco.mj_forward(scene.model, bare_data)
        for _ in range(args.per_round):
            t0 = clock()
            bare_step(scene.model, bare_data)
            bare.append((clock() - t0) / 1e3)
        for _ in range(args.per_round):
            spent.clear()
            t0 = clock()
            i = step(robot, k * dt)
            robot.observe(log, i)
            robot.wait_for_next_tick()
            spent["whole tick"] = clock() - t0
            nothing()
            for name, ns in spent.items():
                per_tick[name].append(ns)
            k += 1
    bare_mean = float(np.mean(bare))
    print(f"{spec.layout().name} ({config.controller.kind}), {args.ticks} ticks from t = {STATE_TIME_S} s; "
          f"bare mj_step median {np.median(bare):.1f} µs, mean {bare_mean:.1f} µs")
    print("| stage | median [µs] | mean [µs] | mean / bare step |")
    print("|---|---|---|---|")
    for name, values in per_tick.items():
        us = np.asarray(values) / 1e3
        print(f"| {name} | {np.median(us):.1f} | {us.mean():.1f} | {us.mean() / bare_mean:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
