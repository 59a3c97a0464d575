"""When the planner is wrong (issue 18): the QP's ZMP constraint with the ``fixed`` or ``none``
planner against eq. 8 with BPB, on the Table 1 pick-up.

    uv run python benchmarks/qp_wrong_planner.py [--out DIR] [--workers N] [--plot-only]

Runs the pick-up for each (controller, planner) of CASES, with the default safety layer (its
balance watch slows or pauses the task when the measured ZMP nears the edge) and without it
(``safety.enabled=false``: what the controller alone does). Writes DIR/CASE.npz (time, F/T ZMP,
CoM x, Στ²) and DIR/summary.json, prints a table and draws docs/qp_wrong_planner.png.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

#: (controller, planner, safety): "guard" the default safety layer, "off" safety.enabled=false
#: "fixed" holds the robot CoM at planner.x_fixed: 0 (over the plate centre, the default) or
#: "fixed15", 0.15 m forward (where BPB has it while reaching, never moved back for the load)
CASES = (("jt", "bpb", "guard"), ("qp", "bpb", "guard"), ("qp", "fixed", "guard"), ("qp", "none", "guard"),
         ("jt", "none", "off"), ("qp", "fixed", "off"), ("qp", "none", "off"), ("qp", "bpb", "off"),
         ("jt", "fixed", "guard"), ("jt", "fixed15", "guard"), ("qp", "fixed15", "guard"))
PLANNERS = {"fixed15": ["planner.kind=fixed", "planner.x_fixed=0.15"]}
SAFETY = {"guard": [], "off": ["safety.enabled=false"]}
KEYS = ("success", "tipped", "aborted", "reason", "zmp_margin_min_m", "max_plate_tilt_deg", "object_lift_m",
        "object_slip_m", "guard_slowed_s", "guard_paused_s", "guard_plan_lag_s", "qp_solve_failures", "com_x_min_m",
        "com_x_max_m")


def run_case(args: tuple[str, str, str, list[str], str]) -> dict:
    from heavylift.analysis.metrics import summarize
    from heavylift.scenario.load import load_scenario
    from heavylift.sim.runner import run_scenario

    controller, planner, safety, extra, out = args
    name = f"{controller}-{planner}-{safety}"
    done = Path(out) / f"{name}.json"
    if done.exists():  # a case already run (the runs take minutes each)
        return json.loads(done.read_text())
    planner_set = PLANNERS.get(planner, [f"planner.kind={planner}"])
    config = load_scenario("pickup", [f"controller.kind={controller}", *planner_set, *extra])
    result = run_scenario(config)
    summary = summarize(result)
    log = result.log.arrays()
    tau2 = (log["tau"].astype(float) ** 2).sum(axis=1)
    hold = log["phase"] == result.log.phases.index("hold") if "hold" in result.log.phases else np.zeros(len(tau2), bool)
    np.savez_compressed(Path(out) / f"{name}.npz", t=log["t"], zmp=log["zmp_ft"].astype(float),
                        com_x=log["com"][:, 0].astype(float), tau2=tau2)
    row = {k: summary.get(k) for k in KEYS}
    row.update(name=name, controller=controller, planner=planner, safety=safety,
               tau2_mean_Nm2=float(tau2.mean()), tau2_hold_Nm2=float(tau2[hold].mean()) if hold.any() else None,
               radius_m=float(config["plate"]["radius"]),
               qp_margin_m=float(config["safety"]["balance"]["zmp_pause_margin_m"]))
    done.write_text(json.dumps(row, default=str))
    return row


def plot(out: Path, rows: list[dict], figure: Path) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(12, 7.5), dpi=110, layout="constrained")
    axes = fig.subplots(2, 2)
    colours = {"jt-bpb": "tab:red", "qp-bpb": "tab:purple", "qp-fixed": "tab:green", "qp-none": "tab:gray",
               "jt-none": "black", "jt-fixed": "tab:olive", "jt-fixed15": "tab:orange", "qp-fixed15": "tab:blue"}
    radius, margin = rows[0]["radius_m"], rows[0]["qp_margin_m"]
    for col, safety in enumerate(("off", "guard")):
        for r in rows:
            if r["safety"] != safety:
                continue
            d = np.load(out / f"{r['name']}.npz")
            key = f"{r['controller']}-{r['planner']}"
            style = "-" if r["controller"] == "qp" else "--"
            planner = {"fixed": "FIXED 0", "fixed15": "FIXED 0.15"}.get(r["planner"], r["planner"].upper())
            label = (f"{'QP' if r['controller'] == 'qp' else 'eq. 8'} + {planner}: "
                     f"{'ok' if r['success'] else ('tipped' if r['tipped'] else 'failed')}, "
                     f"min margin {1000 * r['zmp_margin_min_m']:.0f} mm")
            zx = d["zmp"][:, 0]
            # a tipped run: drawn up to the tick its ZMP first left the plate (after it: nothing physical)
            past = np.flatnonzero(~(np.abs(zx) <= radius))
            end = int(past[0]) + 1 if r["tipped"] and past.size else len(zx)
            axes[0, col].plot(d["t"][:end], zx[:end], style, color=colours[key], lw=1.0, label=label)
            if end < len(zx):
                axes[0, col].plot(d["t"][end - 1], zx[end - 1], "x", color=colours[key], ms=8)
            window = 200
            smooth = np.convolve(d["tau2"], np.ones(window) / window, mode="same")
            axes[1, col].plot(d["t"][:end], smooth[:end] / 1e3, style, color=colours[key], lw=1.0,
                              label=f"{label.split(':')[0]}: mean {r['tau2_mean_Nm2'] / 1e3:.0f} k")
        ax = axes[0, col]
        ax.axhline(radius, color="k", lw=0.8)
        ax.axhline(radius - margin, color="k", lw=0.8, ls=":")
        ax.text(0.2, radius - margin - 0.012, "QP's shrunk edge = watch's pause margin", fontsize=7)
        ax.set_ylim(-0.05, radius + 0.03)
        ax.set_title("safety layer off (the controller alone)" if safety == "off" else
                     "safety layer on (balance watch slows / pauses the task)", fontsize=10)
        ax.set_ylabel("F/T ZMP x [m]")
        ax.legend(fontsize=7, loc="lower left")
        ax.grid(alpha=0.3)
        axes[1, col].set_ylabel("Στ² [10³ N²m²], 0.2 s mean")
        axes[1, col].set_xlabel("time [s]")
        axes[1, col].legend(fontsize=7, loc="upper left")
        axes[1, col].grid(alpha=0.3)
    fig.suptitle("When the planner is wrong: the QP's ZMP constraint with the fixed or no CoM planner "
                 "against eq. 8 with BPB (Table 1 pick-up)", fontsize=10)
    fig.savefig(figure)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="runs/qp_wrong_planner")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--figure", default="docs/qp_wrong_planner.png")
    ap.add_argument("--plot-only", action="store_true")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    if args.plot_only:
        rows = json.loads((out / "summary.json").read_text())
    else:
        jobs = [(c, p, s, SAFETY[s], str(out)) for c, p, s in CASES]
        with ProcessPoolExecutor(args.workers) as pool:
            rows = list(pool.map(run_case, jobs))
        (out / "summary.json").write_text(json.dumps(rows, indent=1, default=str))
    for r in rows:
        print(f"{r['name']:<16} success {r['success']!s:<5} tipped {r['tipped']!s:<5} "
              f"margin {1000 * r['zmp_margin_min_m']:7.1f} mm  tilt {r['max_plate_tilt_deg']:6.2f} deg  "
              f"Στ² {r['tau2_mean_Nm2'] / 1e3:6.1f} k (hold {(r['tau2_hold_Nm2'] or float('nan')) / 1e3:6.1f} k)  "
              f"lift {r['object_lift_m']:.3f} m  slip {1000 * (r['object_slip_m'] or float('nan')):.1f} mm  "
              f"slowed {r['guard_slowed_s']} s paused {r['guard_paused_s']} s  QP fails {r['qp_solve_failures']}"
              f"  {r['reason'] or ''}")
    plot(out, rows, Path(args.figure))
    print(f"-> {args.figure}")


if __name__ == "__main__":
    main()
