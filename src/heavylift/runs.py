"""Run folders: one closed-loop run written as log, resolved config, summary and plots.

The folder is built under a temporary name beside its destination and renamed into place at the
end, so an interrupted or failed run never leaves a half-written folder behind.
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from heavylift.metrics import FAR_X_M, NEAR_X_M, summarize, zmp_from_com_log
from heavylift.outputs import (OutputError, check_output_dir, describe_os_error, make_staging, remove_quietly,
                               replace_folder, staging_name)
from heavylift.simulation import RunResult, run_scenario

LOG_FILE = "log.npz"
CONFIG_FILE = "config.yaml"
SUMMARY_FILE = "summary.json"
SCENE_FILE = "scene.xml"


def default_run_dir(config: dict[str, Any]) -> Path:
    return Path("runs") / f"{config['name']}-{config['planner']['kind']}-seed{config['seed']}"


def _json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return _json_safe(value.item())
    return value


def write_run(result: RunResult, out_dir: Path, plots: bool = True, video: bool = False) -> dict[str, Any]:
    """Write ``result`` into ``out_dir`` atomically and return its summary.

    ``report.html`` is always written; ``video`` adds ``video.mp4`` and ``snapshots.png``
    (replayed from the log, see :mod:`heavylift.render`).
    """
    out_dir = check_output_dir(out_dir, "run")
    summary = summarize(result)
    staging = staging_name(out_dir)
    try:
        make_staging(staging, out_dir)
        log = result.log.arrays()
        dt = result.config["simulation"]["timestep"]
        zmp_com = zmp_from_com_log(log, dt).astype(np.float32)
        result.log.save(staging / LOG_FILE, extra={"zmp_com": zmp_com})
        config = {k: v for k, v in result.config.items()}
        (staging / CONFIG_FILE).write_text(yaml.safe_dump(config, sort_keys=False), encoding="utf-8")
        (staging / SCENE_FILE).write_text(result.scene.xml, encoding="utf-8")
        if plots:
            from heavylift.reports.run_plots import write_run_figures

            full = dict(log, zmp_com=zmp_com, phases=np.array(result.log.phases))
            write_run_figures(staging, full, result.config, summary)
        (staging / SUMMARY_FILE).write_text(json.dumps(_json_safe(summary), indent=2) + "\n", encoding="utf-8")
        if video:
            from heavylift.render import render_run

            render_run(staging)
        from heavylift.reports.html import write_report

        write_report(staging)
        replace_folder(staging, out_dir, "run")
    except OSError as err:  # a full disk while writing: one line, and nothing left behind
        remove_quietly(staging)
        raise OutputError(f"{out_dir}: cannot write the run folder: {describe_os_error(err)} "
                          "(nothing was kept)") from None
    except BaseException:
        remove_quietly(staging)
        raise
    return summary


def run_to_folder(config: dict[str, Any], out_dir: Path | None = None, progress: bool = False,
                  plots: bool = True, video: bool = False) -> tuple[dict[str, Any], Path]:
    """Simulate ``config`` and write its run folder; returns (summary, folder)."""
    from heavylift.bounds import run_folder_bytes

    out = Path(out_dir) if out_dir is not None else default_run_dir(config)
    check_output_dir(out, "run", need_bytes=run_folder_bytes(config, video=video))  # before the simulation
    if video:  # fail before the simulation, not after it
        from heavylift.render import check_offscreen_gl

        check_offscreen_gl()
    result = run_scenario(config, progress=progress)
    return write_run(result, out, plots=plots, video=video), out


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
    ("tau2_near_Nm2", f"Στ² near, palms x < {NEAR_X_M} m [N²m²]", "{:.0f}"),
    ("tau2_far_Nm2", f"Στ² far, palms x > {FAR_X_M} m [N²m²]", "{:.0f}"),
    ("track_err_rms_m", "palm tracking error, RMS [m]", "{:.4f}"),
    ("track_err_max_m", "palm tracking error, max [m]", "{:.4f}"),
    ("com_err_rms_m", "CoM error (x, z), RMS [m]", "{:.4f}"),
    (("circle_com_x_min_m", "circle_com_x_max_m"), "robot CoM x over the turns [m]", "{:.3f} … {:.3f}"),
    (("circle_com_z_min_m", "circle_com_z_max_m"), "robot CoM z over the turns [m]", "{:.3f} … {:.3f}"),
    *_pick(SUMMARY_ROWS, "sim_time_s", "wall_time_s", "real_time_factor"),
]

#: The rows each scenario kind shows (:func:`scenario_kind`); the experiment's friction rows
#: are among the pick-up's, shown only when its summary has them.
ROWS_BY_KIND: dict[str, Sequence[SummaryRow]] = {"pickup": SUMMARY_ROWS, "circle": CIRCLE_ROWS}


def scenario_kind(summary: dict[str, Any]) -> str:
    """``circle`` for a run with circle turns (their metrics are in the summary), else ``pickup``."""
    return "circle" if "tau2_mean_Nm2" in summary else "pickup"

#: The width of the label column: the longest label of any kind.
LABEL_WIDTH = max(len(label) for rows in ROWS_BY_KIND.values() for _, label, _ in rows)


def summary_table(summary: dict[str, Any]) -> str:
    """A short plain-text table of the summary numbers its scenario kind is judged by."""
    lines = []
    for key, label, fmt in ROWS_BY_KIND[scenario_kind(summary)]:
        keys = key if isinstance(key, tuple) else (key,)
        values = [summary.get(k) for k in keys]
        if any(v is None for v in values):
            continue
        finite = all(not (isinstance(v, float) and not math.isfinite(v)) for v in values)
        lines.append(f"  {label:<{LABEL_WIDTH}} {fmt.format(*values) if finite else 'n/a'}")
    return "\n".join(lines)
