"""The summary rows a run is judged by: one table for the CLI's printout and ``report.html``.

Each row is (summary key, label with its unit in brackets, format). ``heavylift run`` prints the
rows of the run's scenario kind (:func:`summary_table`); the report labels every key these rows
name (:func:`label_of`), so the page and the terminal say the same thing in the same words.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from heavylift.analysis.metrics import NEAR_FAR_DIAMETERS

SUMMARY_ROWS: list[tuple[str, str, str]] = [
    ("success", "task succeeded", "{}"),
    ("tipped", "plate tipped (tilt >= limit)", "{}"),
    ("max_plate_tilt_deg", "max plate tilt [deg]", "{:.3f}"),
    ("zmp_x_peak_m", "F/T ZMP x peak [m]", "{:.3f}"),
    ("zmp_margin_min_m", "least F/T ZMP margin (robot only), kept by the balance guard [m]", "{:.3f}"),
    ("floor_cop_margin_min_m", "least floor-contact CoP margin (ground truth) [m]", "{:.3f}"),
    ("rim_lift_max_mm", "plate rim lift off the floor, largest [mm]", "{:.2f}"),
    ("rocked", "plate rocked (rim lift > limit)", "{}"),
    ("support_radius_m", "plate radius [m]", "{:.3f}"),
    ("mass_true_kg", "object mass, true [kg]", "{:.2f}"),
    ("mass_estimate_kg", "object mass, estimated at the end [kg]", "{:.2f}"),
    ("object_lift_m", "object lift [m]", "{:.3f}"),
    ("object_target_error_m", "object off its lift target at the end [m]", "{:.3f}"),
    ("guard_plan_lag_s", "task time lost to slowing / pausing [s]", "{:.2f}"),
    ("object_slip_m", "object slip in the palms [m]", "{:.4f}"),
    ("com_x_final_m", "robot CoM x at the end [m]", "{:.3f}"),
    ("friction_held_time_s", "trunk held still, CoM off reference [s]", "{:.1f}"),
    ("friction_held_com_err_mean_m", "CoM x error while held, mean [m]", "{:.4f}"),
    ("friction_held_com_err_max_m", "CoM x error while held, max [m]", "{:.4f}"),
    ("sim_time_s", "simulated time [s]", "{:.1f}"),
    ("wall_time_s", "wall time [s]", "{:.1f}"),
    ("real_time_factor", "real-time factor", "{:.1f}"),
]


def _pick(rows: list[tuple[str, str, str]], *keys: str) -> list[tuple[str, str, str]]:
    by_key = {row[0]: row for row in rows}
    return [by_key[k] for k in keys if k in by_key]


#: A row's key may be a tuple: the values go into its format in that order (a range: min … max).
SummaryRow = tuple["str | tuple[str, ...]", str, str]

#: The circle of Sec. 4.2 (Figs. 4-5) is judged by its consumed torque and tracking, not a lift.
CIRCLE_ROWS: list[SummaryRow] = [
    *_pick(SUMMARY_ROWS, "success", "tipped", "max_plate_tilt_deg", "zmp_x_peak_m", "zmp_margin_min_m",
           "support_radius_m"),
    ("circle_complete", "circle completed", "{}"),
    ("circle_time_s", "full-speed turns, time [s]", "{:.1f}"),
    ("tau2_mean_Nm2", "Στ² over the turns, mean [N²m²]", "{:.0f}"),
    # x_c, d: the circle's centre x and diameter (analysis.metrics.near_far_x; the paper's circle:
    # NEAR_X_M / FAR_X_M)
    ("tau2_near_Nm2", f"Στ² near, palms x < x_c − {NEAR_FAR_DIAMETERS} d [N²m²]", "{:.0f}"),
    ("tau2_far_Nm2", f"Στ² far, palms x > x_c + {NEAR_FAR_DIAMETERS} d [N²m²]", "{:.0f}"),
    ("track_err_rms_m", "palm tracking error, RMS [m]", "{:.4f}"),
    ("track_err_max_m", "palm tracking error, max [m]", "{:.4f}"),
    ("com_err_rms_m", "CoM error (x, z), RMS [m]", "{:.4f}"),
    (("circle_com_x_min_m", "circle_com_x_max_m"), "robot CoM x over the turns [m]", "{:.3f} … {:.3f}"),
    (("circle_com_z_min_m", "circle_com_z_max_m"), "robot CoM z over the turns [m]", "{:.3f} … {:.3f}"),
    *_pick(SUMMARY_ROWS, "sim_time_s", "wall_time_s", "real_time_factor"),
]

#: On a robot's own feet (``summary["support"] == "feet"``) there is no plate: the logged tilt is
#: the base's, the "rim" is the highest sole corner and ``support_radius_m`` the distance from the
#: soles' hull centre to its front edge (:func:`heavylift.analysis.metrics.summarize`).
FEET_LABELS: dict[str, str] = {
    "tipped": "tipped (a sole lifted > limit, or tilt >= limit)",
    "max_plate_tilt_deg": "max base tilt [deg]",
    "rim_lift_max_mm": "sole lift off the floor, largest [mm]",
    "rocked": "a sole lifted (sole lift > limit)",
    "support_radius_m": "support front edge, from the soles' centre [m]",
}


def support_label(key: str, label: str, summary: Mapping[str, Any]) -> str:
    """``label`` worded for the run's support kind: :data:`FEET_LABELS` on feet, else unchanged."""
    return FEET_LABELS.get(key, label) if summary.get("support") == "feet" else label


#: The rows each scenario kind shows (:func:`scenario_kind`); the experiment's friction rows
#: are among the pick-up's, shown only when its summary has them.
ROWS_BY_KIND: dict[str, Sequence[SummaryRow]] = {"pickup": SUMMARY_ROWS, "circle": CIRCLE_ROWS}


def scenario_kind(summary: Mapping[str, Any]) -> str:
    """``circle`` for a run with circle turns (their metrics are in the summary), else ``pickup``."""
    return "circle" if "tau2_mean_Nm2" in summary else "pickup"


#: The width of the label column: the longest label of any kind.
LABEL_WIDTH = max(len(label) for rows in ROWS_BY_KIND.values() for _, label, _ in rows)


def summary_table(summary: Mapping[str, Any]) -> str:
    """A short plain-text table of the summary numbers its scenario kind is judged by."""
    lines = []
    for key, label, fmt in ROWS_BY_KIND[scenario_kind(summary)]:
        keys = key if isinstance(key, tuple) else (key,)
        values = [summary.get(k) for k in keys]
        if any(v is None for v in values):
            continue
        finite = all(not (isinstance(v, float) and not math.isfinite(v)) for v in values)
        label = support_label(key, label, summary) if isinstance(key, str) else label
        lines.append(f"  {label:<{LABEL_WIDTH}} {fmt.format(*values) if finite else 'n/a'}")
    return "\n".join(lines)


#: Labels of summary keys the CLI does not print but ``report.html`` shows (after the CLI's rows).
REPORT_ONLY_ROWS: list[tuple[str, str, str]] = [
    ("stopped_early", "stopped early (fallen)", "{}"),
    ("zmp_contact_x_peak_m", "floor-contact ZMP x peak [m]", "{:.3f}"),
    ("zmp_margin_min_raw_m", "least F/T ZMP margin, unfiltered [m]", "{:.3f}"),
    ("mass_error_pct", "mass estimate error [%]", "{:.2f}"),
    ("held_at_end", "object held at the end", "{}"),
    ("object_target_m", "object lift target (x, y, z) [m]", "{}"),
    ("object_at_target", "object at its lift target at the end", "{}"),
    ("object_drop_m", "object fall, largest [m]", "{:.3f}"),
    ("dropped", "object dropped", "{}"),
    ("com_x_min_m", "robot CoM x, least [m]", "{:.3f}"),
    ("com_x_max_m", "robot CoM x, greatest [m]", "{:.3f}"),
    ("reason", "why the task failed", "{}"),
    ("aborted", "aborted by the safety layer", "{}"),
    ("faults", "faults detected", "{}"),
    ("faults_injected", "faults injected", "{}"),
    ("guard_margin_min_m", "least predicted ZMP margin, balance guard [m]", "{:.3f}"),
    ("guard_zmp_margin_min_m", "least F/T ZMP margin (low-passed), ZMP watch [m]", "{:.3f}"),
    ("guard_slowed_s", "time slowed by the ZMP watch [s]", "{:.2f}"),
    ("guard_paused_s", "time paused by the ZMP watch [s]", "{:.2f}"),
    ("torque_rate_limited_ticks", "ticks with the torque rate limited", "{}"),
    ("ft_load_steps", "F/T load steps taken for the object", "{}"),
    ("circle_com_x_min_m", "robot CoM x over the turns, least [m]", "{:.3f}"),
    ("circle_com_x_max_m", "robot CoM x over the turns, greatest [m]", "{:.3f}"),
    ("circle_com_z_min_m", "robot CoM z over the turns, least [m]", "{:.3f}"),
    ("circle_com_z_max_m", "robot CoM z over the turns, greatest [m]", "{:.3f}"),
    ("friction_enabled", "joint friction in the plant", "{}"),
    ("friction_compensation", "friction compensation", "{}"),
    ("com_x_err_mean_m", "CoM x error after the settle, mean [m]", "{:.4f}"),
    ("com_x_err_max_m", "CoM x error after the settle, max [m]", "{:.4f}"),
    ("controller", "whole-body controller", "{}"),
    ("qp_solver", "QP solver", "{}"),
    ("qp_solve_failures", "QP solve failures (eq. 8's torques that tick)", "{}"),
    ("qp_relaxed_solves", "QP ticks solved without the joint-range rows", "{}"),
    ("qp_solve_us", "QP solve time [µs]", "{}"),
]


def row_labels() -> dict[str, tuple[str, str]]:
    """{summary key: (label, format)}: every single-key row of every kind as the CLI words it (the
    first kind's row wins), then :data:`REPORT_ONLY_ROWS`; in that order."""
    labels: dict[str, tuple[str, str]] = {}
    for rows in [*ROWS_BY_KIND.values(), REPORT_ONLY_ROWS]:
        for key, label, fmt in rows:
            if isinstance(key, str):
                labels.setdefault(key, (label, fmt))
    return labels
