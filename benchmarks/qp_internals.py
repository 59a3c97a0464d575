"""The QP controller's internals tick by tick (docs/qp.md, "circle g1"): joint positions against
their ranges, the q̈ bounds and which of them bind, failed (eq. 8 fallback) ticks, the ZMP rows'
slack in the model against the F/T ZMP.

    uv run python benchmarks/qp_internals.py SCENARIO --robot NAME [--npz OUT.npz] [--every S] [KEY=VALUE ...]

SCENARIO as in ``benchmarks/qp_compare.py`` (``table1``, ``quick``, ``circle`` or a file). Prints,
per mapped joint, its range, the extremes it reached, its top speed and |q̈|, and the ticks it
spent at a q̈ bound; then every ``--every`` s (0.25) the F/T ZMP, the least ZMP-row slack of the
model [mm] and the joints at a q̈ bound. ``--npz`` keeps every tick's arrays.
"""
import argparse
import json

import numpy as np
from qp_compare import resolve

from heavylift.analysis.metrics import summarize
from heavylift.core.control.qp.controller import QpController
from heavylift.scenario.load import load_scenario
from heavylift.sim import runner as S


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("scenario")
    p.add_argument("--robot", default=None)
    p.add_argument("--npz", default=None)
    p.add_argument("--every", type=float, default=0.25)
    p.add_argument("overrides", nargs="*", metavar="KEY=VALUE")
    args = p.parse_intermixed_args()
    scen, extra = resolve(args.scenario, args.robot)
    cfg = load_scenario(scen, [*extra, "controller.kind=qp", *args.overrides])
    rec: dict[str, list] = {k: [] for k in ("q", "qdot", "low", "high", "qddot", "solved", "zmp_slack")}
    info: dict[str, object] = {}
    orig = QpController.step

    def step(self, *a):
        tau = orig(self, *a)
        n = self._n
        info.setdefault("names", list(self.robot.joint_names))
        info.setdefault("range", self.robot.joint_range.copy())
        rec["q"].append(self.robot.q.copy())
        rec["qdot"].append(self.robot.qdot.copy())
        rec["low"].append(self.lower[:n].copy())
        rec["high"].append(self.upper[:n].copy())
        rec["solved"].append(self.last_solved)
        k = len(self.upper) - 2 * n
        if self.last_solved:
            rec["qddot"].append(self.qddot.copy())
            rec["zmp_slack"].append((self.upper[2 * n:] - self.A[n:] @ self.qddot) / self._zmp_force_z)
        else:
            rec["qddot"].append(np.full(n, np.nan))
            rec["zmp_slack"].append(np.full(k, np.nan))
        return tau

    QpController.step = step
    r = S.run_scenario(cfg)
    s = summarize(r)
    log = r.log.arrays()
    a = {k: np.array(v) for k, v in rec.items()}
    m = len(a["q"])
    a["t"], a["zmp_ft"] = log["t"][:m], log["zmp_ft"][:m]
    if args.npz:
        np.savez(args.npz, **a, range=info["range"])
    names, rng = info["names"], info["range"]
    q, qd, qdd = a["q"], a["qdot"], a["qddot"]
    at_low = np.abs(qdd - a["low"]) < 1e-6
    at_high = np.abs(qdd - a["high"]) < 1e-6
    keys = ("success", "reason", "zmp_margin_min_m", "qp_solve_failures")
    print(json.dumps({k: s.get(k) for k in keys}, default=str))
    print(f"ticks {m}, failed (eq. 8 fallback) {int((~a['solved']).sum())}")
    for j, name in enumerate(names):
        print(f"{name:28s} range [{rng[j, 0]:+.3f}, {rng[j, 1]:+.3f}]  q [{q[:, j].min():+.3f}, {q[:, j].max():+.3f}]"
              f"  |q̇| {np.abs(qd[:, j]).max():.2f} rad/s  |q̈| {np.nanmax(np.abs(qdd[:, j])):.0f} rad/s²"
              f"  at a q̈ bound {int(at_low[:, j].sum() + at_high[:, j].sum())} ticks")
    step_ticks = max(1, int(round(args.every / cfg.simulation.timestep)))
    for i in range(0, m, step_ticks):
        bound = [names[j] + ("-" if at_low[i, j] else "+") for j in range(len(names)) if at_low[i, j] or at_high[i, j]]
        print(f"t {a['t'][i]:6.2f}  F/T ZMP ({a['zmp_ft'][i, 0]:+.3f}, {a['zmp_ft'][i, 1]:+.3f}) m"
              f"  ZMP-row slack {1e3 * np.nanmin(a['zmp_slack'][i]):+6.1f} mm  at q̈ bounds: {' '.join(bound)}")


if __name__ == "__main__":
    main()
