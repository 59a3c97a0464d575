"""Can one arm follow a scenario's circle with its palm target's full pose inside the joint ranges,
by a local (continuation) solution as a QP finds it? (docs/qp.md, "circle g1")

    uv run python benchmarks/circle_reach.py SCENARIO [--robot NAME] [--start LOG.npz --at T] [--trunk none|pitch|all]

The left palm's position and the fingers-forward orientation of the run's targets, along the
circle of the scenario's ``circle`` task from its near point over the top (two turns, 2° steps):
each step a bounded least-squares inverse kinematics (position [m], orientation weighted 0.1 m/rad,
joint ranges as bounds) warm-started at the last step's solution, with a small pull (1e-3) to
it. The start: the joints of ``LOG.npz`` (a run log, or ``qp_internals.py --npz``) at time T [s],
or else the solution at the near point from the home pose. ``--trunk``: which trunk joints move
with the arm (by symmetry both arms keep the waist's yaw and roll at 0; its pitch serves both).
Prints every 20° (and every step a joint is at its stop or the solution jumps) the position and
orientation errors and the joints at their stops. ``--points``: is each 30° point reachable at all
(the best of 40 random starts, no continuation)?
"""
import argparse
import math

import numpy as np
from qp_compare import resolve
from scipy.optimize import least_squares
from scipy.spatial.transform import Rotation

from heavylift.core.planning.sequencer import palm_orientation
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import build_control_loop

ROT_WEIGHT = 0.1  # [m/rad]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("--robot", default=None)
    p.add_argument("--start", default=None)
    p.add_argument("--at", type=float, default=0.0)
    p.add_argument("--trunk", choices=("none", "pitch", "all"), default="none")
    p.add_argument("--points", action="store_true",
                   help="instead: each 30° point on its own, the best of 40 random starts in the ranges")
    args = p.parse_args()
    scen, extra = resolve(args.scenario, args.robot)
    cfg = load_scenario(scen, extra)
    circle = next(t.circle for t in cfg.tasks if t.circle is not None)
    asm = build_control_loop(cfg)
    robot = asm.robot_model
    names, rng, layout = robot.joint_names, robot.joint_range, robot.layout
    target_rot = palm_orientation("left", layout.palm_finger["left"], layout.palm_normal["left"])
    trunk = list(layout.spec.trunk)
    moving = list(layout.spec.arms["left"]) + {"none": [], "pitch": [n for n in trunk if "pitch" in n],
                                               "all": trunk}[args.trunk]
    free = [names.index(n) for n in moving]
    q0 = asm.home.copy()
    if args.start:
        d = np.load(args.start)
        t = d["t"]
        q0 = d["q"][int(np.argmin(np.abs(t - args.at)))].copy()
    lo, hi = rng[free, 0], rng[free, 1]

    def residual(x, p_goal, x_prev):
        q = q0.copy()
        q[free] = x
        robot.update(q, np.zeros(len(q)))
        e = robot.palm_position("left") - p_goal
        r = Rotation.from_matrix(target_rot @ robot.palm_rotation("left").T).as_rotvec()
        return np.r_[e, ROT_WEIGHT * r, 1e-3 * (x - x_prev)]

    def point(deg):
        th = math.radians(180.0 - deg)  # 0°: the near point (x − r), 90°: the top, 180°: the far point
        r = 0.5 * circle.diameter
        return np.array([circle.x + r * math.cos(th), circle.y, circle.z + r * math.sin(th)])

    if args.points:
        rs = np.random.default_rng(0)
        for deg in range(0, 360, 30):
            best = min((least_squares(residual, x0, bounds=(lo, hi), args=(point(deg), x0))
                        for x0 in [np.clip(q0[free], lo, hi)] + [rs.uniform(lo, hi) for _ in range(40)]),
                       key=lambda sol: float(np.sum(sol.fun[:6] ** 2)))
            e = best.fun
            print(f"{deg:4d}° {np.round(point(deg), 3)} palm {1e3 * np.linalg.norm(e[:3]):6.1f} mm "
                  f"{math.degrees(np.linalg.norm(e[3:6]) / ROT_WEIGHT):5.1f}°  q {np.round(best.x, 2)}")
        return
    x = q0[free].copy()
    if not args.start:
        x = least_squares(residual, np.clip(x, lo, hi), bounds=(lo, hi), args=(point(0), x)).x
    for deg in range(0, 721, 2):
        sol = least_squares(residual, np.clip(x, lo, hi), bounds=(lo, hi), args=(point(deg), x))
        jump = float(np.abs(sol.x - x).max())
        x = sol.x
        e = residual(x, point(deg), x)
        stops = [moving[i] for i in range(len(free)) if min(x[i] - lo[i], hi[i] - x[i]) < 1e-3]
        if deg % 20 == 0 or stops or jump > 0.1:
            turn = math.degrees(np.linalg.norm(e[3:6]) / ROT_WEIGHT)
            print(f"{deg:4d}° palm {1e3 * np.linalg.norm(e[:3]):6.1f} mm {turn:5.1f}°"
                  f"  step {jump:.3f} rad  q {np.round(x, 2)}  at stops: {' '.join(stops)}")


if __name__ == "__main__":
    main()
