"""jt vs qp (issue 18): one run's summary plus the reaching-phase errors and the controller tick.

    uv run python benchmarks/qp_compare.py SCENARIO jt|qp [KEY=VALUE ...]

Prints JSON: the summary keys of the README's QP table, the palm (3D, plant) and CoM x errors
RMS over the ``approach`` phase [m], mean Στ² over the run and the hold [N²m²], and the
median/p99 of every controller ``step`` call of the run [µs].
"""
import json
import sys
import time

import numpy as np

from heavylift.scenario.load import load_scenario
from heavylift.sim import runner as S
from heavylift.core.controller import WholeBodyController
from heavylift.analysis.metrics import summarize
from heavylift.core.qp_controller import QpController
scen, kind = sys.argv[1], sys.argv[2]
extra = sys.argv[3:]
cfg = load_scenario(scen, [f"controller.kind={kind}"] + extra)
ticks = []
def wrap(cls):
    orig = cls.step
    def step(self, *a):
        t = time.perf_counter()
        r = orig(self, *a)
        ticks.append(time.perf_counter() - t)
        return r
    cls.step = step
wrap(QpController if kind == "qp" else WholeBodyController)
r = S.run_scenario(cfg)
s = summarize(r)
log = r.log.arrays()
ph = {n: i for i, n in enumerate(r.log.phases)}
out = {k: s.get(k) for k in ["success", "reason", "zmp_margin_min_m", "object_slip_m", "object_lift_m",
       "max_plate_tilt_deg", "controller", "qp_solver", "qp_solve_failures", "qp_solve_us",
       "tau2_mean_Nm2", "tau2_near_Nm2", "tau2_far_Nm2", "track_err_rms_m", "com_err_rms_m", "wall_time_s"]}
tau2 = (log["tau"].astype(float) ** 2).sum(1)
out["tau2_mean_run_Nm2"] = float(tau2.mean())
if "hold" in ph:
    out["tau2_mean_hold_Nm2"] = float(tau2[log["phase"] == ph["hold"]].mean())
if "approach" in ph:
    m = log["phase"] == ph["approach"]
    pe = np.linalg.norm(log["palm"][m] - log["palm_target"][m], axis=2)
    d = (log["com_desired"][m] - log["com"][m]).astype(float)
    out["reach_palm_err_rms_m"] = float(np.sqrt(np.mean(pe ** 2)))
    out["reach_com_x_err_rms_m"] = float(np.sqrt(np.mean(d[:, 0] ** 2)))
    out["reach_com_xz_err_rms_m"] = float(np.sqrt(np.mean(d[:, 0] ** 2 + d[:, 2] ** 2)))
tk = np.array(ticks) * 1e6
out["controller_tick_us"] = {"median": float(np.median(tk)), "p99": float(np.percentile(tk, 99))}
print(json.dumps(out, indent=1, default=str))
