"""The floating-base QP's tick cost (:mod:`heavylift.core.control.qp.floating_base`), TALOS on its
active legs at half-sitting, both soles down, a 6 kg load estimate at the hands and hand tasks on.

    uv run python benchmarks/floating_base_tick.py [--robot talos] [--rounds 7] [--calls 200]

Timed with ``timeit`` (rounds of ``--calls`` calls; the lowest round is the least disturbed by the
machine's other jobs, the median shows its load), by the wall clock and by this process's CPU time
(``time.process_time``: on a shared machine the wall clock also counts the time other jobs held the
core): the state update (``set_state``: MuJoCo's
``mj_forward`` on the controller's model), the base estimate (IMU + soles' kinematics), the
assembly and daqp's solve (``solve``) and the whole tick. Printed per part [µs].
"""

from __future__ import annotations

import argparse
import time
import timeit

import numpy as np

from heavylift.core.control.qp.floating_base import FloatingBaseQp, FloatingBaseTargets
from heavylift.core.estimation.base_pose import BasePoseEstimator
from heavylift.core.estimation.imu import ImuReading
from heavylift.robots import build_robot, load_robot_spec


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="talos")
    parser.add_argument("--rounds", type=int, default=7)
    parser.add_argument("--calls", type=int, default=200)
    args = parser.parse_args()
    built = build_robot(load_robot_spec(args.robot), active_legs=True)
    qp = FloatingBaseQp(built, armature=0.02)
    est = BasePoseEstimator(built)
    q, qdot = built.home.copy(), np.zeros(built.dof)
    imu = ImuReading(np.array([1.0, 0.0, 0.0, 0.0]), np.zeros(3), np.array([0.0, 0.0, 9.81]), 0.0)
    state = est.update(q, qdot, imu)
    qp.set_state(state.qpos(), state.qvel(), q, qdot)
    d = qp.data
    hands = {s: (d.site_xpos[qp.palm_sites[s]].copy(), np.array([1.0, 0.0, 0.0, 0.0])) for s in ("left", "right")}
    targets = FloatingBaseTargets(com=d.subtree_com[qp.base_body] + [0.0, 0.0, -0.02],
                                  pelvis_quat=d.xquat[qp.base_body].copy(), posture=built.home.copy(),
                                  hands=hands, load_mass=6.0)

    def tick() -> None:
        s = est.update(q, qdot, imu)
        qp.set_state(s.qpos(), s.qvel(), q, qdot)
        qp.solve(targets)

    parts = {"base estimate": lambda: est.update(q, qdot, imu),
             "set_state (mj_forward)": lambda: qp.set_state(state.qpos(), state.qvel(), q, qdot),
             "solve (assembly + daqp)": lambda: qp.solve(targets), "whole tick": tick}
    print(f"{args.robot}: {qp.nx} variables ({qp.nv} q̈ + {qp.nf} wrench), {qp.rows} constraint rows "
          f"({6 + qp.nf} equalities)")
    for name, fn in parts.items():
        wall = np.array(timeit.repeat(fn, number=args.calls, repeat=args.rounds)) / args.calls * 1e6
        cpu = np.array(timeit.repeat(fn, number=args.calls, repeat=args.rounds, timer=time.process_time)
                       ) / args.calls * 1e6
        print(f"  {name}: wall lowest {wall.min():.0f} µs, median {np.median(wall):.0f} µs; "
              f"CPU lowest {cpu.min():.0f} µs, median {np.median(cpu):.0f} µs")


if __name__ == "__main__":
    main()
