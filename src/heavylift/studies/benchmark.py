"""The 1 kHz loop against bare physics, measured in one process, interleaved so drift cancels.

Three things are timed from the same mid-lift state of the pick-up (the box held at x ≈ 0.6 m,
the heaviest moment): a bare ``mj_step`` of the plant (the physical limit of the loop), the
controller tick alone (sensors in, torques out) and the full closed-loop tick with logging on.
Rounds alternate between the three so that a machine slowing down or speeding up during the
measurement affects all of them alike.

:func:`bench_report` (``heavylift bench``) does this for the default pick-up (the top-level keys)
and for every shipped robot profile on its own pick-up (``robots``: the same keys per robot, so
the controller's cost can be read against its DOF count and model size). The robots are measured
one after another, each interleaved within itself: compare ratios across robots, and absolute
figures only at a similar load average (both are in each entry).
"""

from __future__ import annotations

import os
import platform
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, Callable

import mujoco
import numpy as np

from heavylift.scenario.changes import Change, Changes, as_changes
from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import Scenario
from heavylift.sim.factories import scene_spec
from heavylift.sim.plant import FtSensor, SimulatedRobot, settle_plant
from heavylift.sim.runner import FALLEN_TILT_DEG, build_control_loop, run_scenario
from heavylift.sim.scene import build_scene

#: Simulated time at which the timing starts: the weight is on the palms, the lift under way [s].
STATE_TIME_S = 12.0


@dataclass
class Timing:
    samples_us: np.ndarray

    def stats(self) -> dict[str, float]:
        # p10: on a loaded machine the low percentiles are the ticks that ran without being preempted
        return {"median": float(np.median(self.samples_us)), "p99": float(np.percentile(self.samples_us, 99)),
                "p10": float(np.percentile(self.samples_us, 10))}


def _machine() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return {"cpu": cpu, "cores": os.cpu_count(), "python": platform.python_version(),
            "mujoco": mujoco.__version__, "numpy": np.__version__, "platform": platform.platform()}


def _load_average() -> list[float] | None:
    """The 1-, 5- and 15-minute load averages, or None where the OS does not give them."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None


def _time_calls(fn: Callable[[], Any], n: int, out: list[float]) -> None:
    clock = time.perf_counter_ns
    for _ in range(n):
        t0 = clock()
        fn()
        out.append((clock() - t0) / 1000.0)


def measure_loop(rounds: int = 40, per_round: int = 100, scenario: str = "pickup",
                 changes: Changes = (), state_time_s: float = STATE_TIME_S,
                 whole_run: bool = True) -> dict[str, Any]:
    """Median and p99 [µs] of the bare step, the controller tick and the closed-loop tick
    (``changes`` to the scenario, e.g. ``{"controller.kind": "qp"}``), from the state at
    ``state_time_s`` [s]; with ``whole_run``, also the wall time of the whole run (else those
    keys are None: tests use that, with a few rounds of a few ticks)."""
    return measure_config(load_scenario(scenario, changes), scenario, rounds, per_round,
                          state_time_s, whole_run)


def bench_plant(config: Scenario, spare_rows: int) -> tuple[Any, Any, Any, Any, SimulatedRobot]:
    """The plant and closed loop of a timing run: (scene spec, scene, MjData, the control loop's
    parts, simulated robot),
    settled at the home pose, its log given ``spare_rows`` rows past the run's capacity (a timed
    loop logs past the run's end)."""
    spec = scene_spec(config)
    scene = build_scene(spec)
    data = mujoco.MjData(scene.model)
    parts = build_control_loop(config, spec)
    loop = parts.loop
    settle_plant(scene, data, parts.home)
    robot = SimulatedRobot(scene, data, FtSensor(scene, config.sensor.ft_noise_std, 0.0,
                                                 np.random.default_rng(config.seed)))
    log = loop.log
    for name, arr in log.data.items():
        log.data[name] = np.concatenate([arr, np.zeros((spare_rows, *arr.shape[1:]), dtype=arr.dtype)])
    log.capacity += spare_rows
    return spec, scene, data, parts, robot


def measure_config(config: Scenario, scenario: str, rounds: int = 40, per_round: int = 100,
                   state_time_s: float = STATE_TIME_S, whole_run: bool = True) -> dict[str, Any]:
    """:func:`measure_loop` of a loaded scenario (``scenario``: its name, for the report)."""
    dt = config.simulation.timestep
    spec, scene, data, parts, robot = bench_plant(config, rounds * per_round + 1)
    loop = parts.loop
    log = loop.log
    ticks = int(round(state_time_s / dt))
    for k in range(ticks):
        i = loop.step(robot, k * dt)
        robot.observe(log, i)
        robot.wait_for_next_tick()
    state_phase = loop.sequencer.sample(ticks * dt)[0]
    # The closed loop runs on from the timed state (a monitor that saw time jump back would
    # rightly call it an encoder fault); each round the bare step is timed on a copy of the
    # live state, so both see the same physics.
    spec_state = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(scene.model, spec_state))
    bare_data = mujoco.MjData(scene.model)
    controller, targets = loop.controller, loop._targets
    bare: list[float] = []
    tick: list[float] = []
    closed: list[float] = []
    model = scene.model
    k_now = [ticks]

    def closed_tick() -> None:
        i = loop.step(robot, k_now[0] * dt)
        if robot.observe(log, i) > FALLEN_TILT_DEG:
            raise RuntimeError("the benchmark state fell over")
        robot.wait_for_next_tick()
        k_now[0] += 1

    load_before = _load_average()
    for _ in range(rounds):
        mujoco.mj_getState(model, data, state, spec_state)
        mujoco.mj_setState(model, bare_data, state, spec_state)
        mujoco.mj_forward(model, bare_data)
        _time_calls(lambda: mujoco.mj_step(model, bare_data), per_round, bare)
        q, qdot = (a.copy() for a in robot.read_encoders())
        fz = float(robot.read_wrench()[2])
        eps = loop.epsilon(k_now[0] * dt)
        _time_calls(lambda: controller.step(q, qdot, fz, targets, eps), per_round, tick)  # noqa: B023 - timed now
        _time_calls(closed_tick, per_round, closed)
    load_after = _load_average()
    faults = len(parts.monitor.outcome.faults) if parts.monitor is not None else 0

    rtf = wall = log_mb_per_min = None
    if whole_run:
        wall = time.perf_counter()
        full = run_scenario(config)
        wall = time.perf_counter() - wall
        rtf = float(full.log.arrays()["t"][-1]) / wall
        log_mb_per_min = full.log.nbytes() / (full.log.capacity * dt) * 60.0 / 1e6

    b, c, cl = Timing(np.array(bare)), Timing(np.array(tick)), Timing(np.array(closed))
    # the ratio round by round (each round's 3 x 100 ticks within a few tens of ms): a machine
    # whose load changes during the measurement moves both medians of a round alike
    per_round_ratio = (np.median(np.reshape(closed, (rounds, per_round)), axis=1)
                       / np.median(np.reshape(bare, (rounds, per_round)), axis=1))
    return {
        "scenario": scenario,
        "robot": spec.layout().name,
        "dof": len(spec.layout().joint_names),
        # the controller's own model of the robot (its kinematics and g(q) are a part of each tick):
        # bodies without MuJoCo's world body, and velocity DOFs (nv); the plant's, box and plate included
        "model_bodies": controller.robot.model.nbody - 1,
        "model_nv": controller.robot.model.nv,
        "plant_bodies": model.nbody - 1,
        "plant_nv": model.nv,
        "controller": config.controller.kind,
        "state_time_s": state_time_s,
        "state_phase": state_phase,
        "samples_each": rounds * per_round,
        "bare_step_us": b.stats(),
        "controller_tick_us": c.stats(),
        "closed_loop_tick_us": cl.stats(),
        "ratio_closed_to_bare": cl.stats()["median"] / b.stats()["median"],
        "ratio_closed_to_bare_by_round": {"median": float(np.median(per_round_ratio)),
                                          "min": float(per_round_ratio.min()),
                                          "max": float(per_round_ratio.max())},
        "loop_overhead_us": cl.stats()["median"] - b.stats()["median"],
        "controller_share_of_period": c.stats()["median"] / (dt * 1e6),
        "real_time_factor": rtf,
        "pickup_wall_time_s": wall,
        "log_mb_per_sim_minute": log_mb_per_min,
        "faults_during_timing": faults,
        # 1-, 5- and 15-minute load averages before and after the timed rounds: timings on a
        # shared machine are only comparable at a similar load (cores: machine.cores)
        "load_average": {"before": load_before, "after": load_after},
        "machine": _machine(),
    }


def robot_configs(changes: Sequence[Change] = ()) -> dict[str, tuple[str, Scenario]]:
    """Every shipped robot profile's own pick-up (:func:`heavylift.studies.chart.robot_pickup`),
    with ``changes`` on top: profile name → (scenario name, config)."""
    from heavylift.robots.spec import shipped_profiles
    from heavylift.studies.chart import robot_pickup

    out = {}
    for name in shipped_profiles():
        pickup = robot_pickup(name)
        out[name] = (pickup.scenario, load_scenario(pickup.scenario, [*as_changes(pickup.changes), *changes]))
    return out


def bench_report(rounds: int = 40, per_round: int = 100, changes: Sequence[Change] = (),
                 state_time_s: float = STATE_TIME_S, whole_run: bool = True,
                 progress: Callable[[str], None] | None = None) -> dict[str, Any]:
    """The default pick-up's figures (top-level keys) and ``robots``: the same figures of every
    shipped profile on its own pick-up. A robot whose pick-up is the default one, config for
    config (the default robot's), is not measured twice: its entry is the top-level figures."""
    default = load_scenario("pickup", changes)
    configs = robot_configs(changes)  # every config loaded (and checked) before any timing
    report = measure_config(default, "pickup", rounds, per_round, state_time_s, whole_run)
    robots: dict[str, dict[str, Any]] = {}
    for name, (scenario, config) in configs.items():
        same = config == default
        if progress is not None:
            progress(f"{name}: the default pick-up's figures" if same else f"timing {name}")
        entry = report if same else measure_config(config, scenario, rounds, per_round, state_time_s, whole_run)
        robots[name] = {k: v for k, v in entry.items() if k != "machine"}
    report["robots"] = robots
    return report
