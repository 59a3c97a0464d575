"""What a run achieved: the numbers of ``summary.json``, computed from the log."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.simulation import RunResult

GRAVITY = 9.81


def zmp_from_com_log(log: dict[str, NDArray[Any]], dt: float, smoothing_s: float = 0.02) -> NDArray[np.float64]:
    """Eq. 5 along the logged trajectory of the total CoM (robot + estimated object) [m].

    The total CoM is eq. 3 with the controller's own quantities; its acceleration is the
    derivative of the logged CoM velocity, averaged over ``smoothing_s`` to keep the
    differentiation from amplifying the solver's tick-to-tick noise.
    """
    m_rob = 52.0
    m_obj = np.nan_to_num(log["mass_estimate"].astype(float))
    x_rob, z_rob = log["com"][:, 0].astype(float), log["com"][:, 2].astype(float)
    x_obj, z_obj = log["x_obj"].astype(float), log["z_obj"].astype(float)
    total = m_rob + m_obj
    x_c = (m_rob * x_rob + m_obj * x_obj) / total
    z_c = (m_rob * z_rob + m_obj * z_obj) / total
    if len(x_c) < 3:
        return x_c
    xd = np.gradient(x_c, dt)
    xdd = np.gradient(xd, dt)
    width = max(1, int(round(smoothing_s / dt)))
    if width > 1 and len(xdd) > width:
        xdd = np.convolve(xdd, np.ones(width) / width, mode="same")
    return x_c - z_c / GRAVITY * xdd


def _phase_start(result: RunResult, phase: str) -> float:
    return next((t for t, name in result.phase_starts if name == phase), math.nan)


def summarize(result: RunResult) -> dict[str, Any]:
    """The summary.json of a run (keys as in the pick-up issue, plus a few more)."""
    config = result.config
    log = result.log.arrays()
    t = log["t"]
    radius = config["plate"]["radius"]
    tilt = log["plate_tilt"].astype(float)
    max_tilt = float(np.nanmax(tilt)) if len(tilt) else math.nan
    tipped = bool(max_tilt >= config["success"]["max_tilt_deg"])
    zmp = log["zmp_ft"].astype(float)
    valid = np.isfinite(zmp).all(axis=1)
    margin = radius - np.linalg.norm(zmp[valid], axis=1)
    summary: dict[str, Any] = {
        "scenario": config["name"],
        "planner": config["planner"]["kind"],
        "seed": config["seed"],
        "success": False,
        "tipped": tipped,
        "stopped_early": result.stopped_early,
        "max_plate_tilt_deg": max_tilt,
        "support_radius_m": radius,
        "zmp_x_peak_m": float(np.max(zmp[valid, 0])) if valid.any() else math.nan,
        "zmp_margin_min_m": float(np.min(margin)) if valid.any() else math.nan,
        "mass_true_kg": config["object"]["mass"] if config["object"]["present"] else 0.0,
        "mass_estimate_kg": float(log["mass_estimate"][-1]) if len(t) else math.nan,
        "com_x_final_m": float(log["com"][-1, 0]) if len(t) else math.nan,
        "com_x_min_m": float(np.min(log["com"][:, 0])) if len(t) else math.nan,
        "com_x_max_m": float(np.max(log["com"][:, 0])) if len(t) else math.nan,
        "sim_time_s": float(t[-1]) if len(t) else 0.0,
        "wall_time_s": result.wall_time_s,
        "real_time_factor": float(t[-1] / result.wall_time_s) if len(t) and result.wall_time_s > 0 else math.nan,
    }
    contact = log["zmp_contact"].astype(float)
    cvalid = np.isfinite(contact).all(axis=1)
    summary["zmp_contact_x_peak_m"] = float(np.max(contact[cvalid, 0])) if cvalid.any() else math.nan
    if config["object"]["present"] and len(t):
        obj = log["object_pos"].astype(float)
        lift = float(obj[-1, 2] - obj[0, 2])
        summary["object_lift_m"] = lift
        mid = log["palm"].astype(float).mean(axis=1)
        rel = obj - mid
        lift_start = _phase_start(result, "lift")
        after = t >= lift_start if math.isfinite(lift_start) else np.zeros(len(t), dtype=bool)
        if after.any():
            ref = rel[np.argmax(after)]
            summary["object_slip_m"] = float(np.max(np.linalg.norm(rel[after] - ref, axis=1)))
        else:
            summary["object_slip_m"] = math.nan
        # held to the end: the box still rides between the palms in the last second
        tail = t >= t[-1] - 1.0
        held = bool(np.max(np.linalg.norm(rel[tail] - rel[-1], axis=1)) < 0.02 and abs(rel[-1, 2]) < 0.1)
        summary["held_at_end"] = held
        summary["mass_error_pct"] = 100.0 * (summary["mass_estimate_kg"] - summary["mass_true_kg"]) / summary["mass_true_kg"]
        summary["success"] = bool(
            lift >= config["success"]["min_lift_m"] and held and not tipped and not result.stopped_early
        )
    else:
        summary["success"] = bool(not tipped and not result.stopped_early)
    return summary
