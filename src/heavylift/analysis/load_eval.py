"""Offline check of the load estimator (:mod:`heavylift.core.estimation.load`) on a run's log.

The estimator is replayed on what the controller logged, the encoders ``q``, ``qdot`` and the F/T
wrench ``ft``, through the controller's own model of the run's scenario; only the *truth* it is
judged against comes from the plant's channels (``object_pos``, ``object_quat``) and the scenario
(``object.mass``, ``object.com_offset``).

Lift-off is the first tick at which the box's lowest corner is ``LIFT_OFF_CLEARANCE`` above the top
of its stand (the support carries nothing after it); the lift lasts to the last ``lift`` tick.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.analysis.support_metrics import lowpass
from heavylift.core.estimation.load import LoadEstimator
from heavylift.scenario.schema import Scenario

__all__ = ["replay_load_estimates", "true_load_com", "lift_off_index", "evaluate_load"]

#: Clearance of the box's lowest corner above its stand that counts as lift-off [m].
LIFT_OFF_CLEARANCE = 0.001
#: From this long after lift-off the estimate must be converged (issue 19) [s].
SETTLED_AFTER_S = 1.5


def _rotations(quat: NDArray[Any]) -> NDArray[np.float64]:
    """Rotation matrices (n, 3, 3) of unit quaternions (w, x, y, z) (n, 4)."""
    q = np.asarray(quat, dtype=float)
    q = q / np.linalg.norm(q, axis=1, keepdims=True)
    w, x, y, z = q.T
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], axis=1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], axis=1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], axis=1),
    ], axis=1)


def true_load_com(log: dict[str, NDArray[Any]], config: Scenario) -> NDArray[np.float64]:
    """The load's true CoM in the world frame (n, 3) [m]: box centre + R·com_offset (plant truth)."""
    offset = np.asarray(config.object.com_offset, dtype=float)
    return log["object_pos"].astype(float) + _rotations(log["object_quat"]) @ offset


def lift_off_index(log: dict[str, NDArray[Any]], config: Scenario) -> int | None:
    """First tick at which the box's lowest corner clears its stand by :data:`LIFT_OFF_CLEARANCE`."""
    obj = config.object
    half = 0.5 * np.asarray(obj.size, dtype=float)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * half
    lowest = (log["object_pos"][:, 2].astype(float)
              + (_rotations(log["object_quat"])[:, 2, :] @ corners.T).min(axis=1))
    stand_top = obj.z - half[2]
    above = np.flatnonzero(lowest > stand_top + LIFT_OFF_CLEARANCE)
    return int(above[0]) if len(above) else None


def replay_load_estimates(log: dict[str, NDArray[Any]], config: Scenario,
                          momentum: bool = True) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The estimator run over the log: mass (n,) [kg] and CoM (x, y) (n, 2) [m].

    The bias is tared over the scenario's ``estimator.tare_s``, as the run's loop does; the model is
    the controller's (robot.model, robot.mass_error_kg, plate thickness).
    """
    from heavylift.sim.runner import build_control_loop

    robot = build_control_loop(config).robot_model
    dt = config.simulation.timestep
    est = LoadEstimator(robot, cutoff_hz=config.estimator.cutoff_hz, dt=dt, momentum=momentum)
    n = len(log["t"])
    n_tare = int(round(config.estimator.tare_s / dt))
    mass, com = np.zeros(n), np.zeros((n, 2))
    q, qdot, ft = log["q"], log["qdot"], log["ft"]
    est.start_tare()
    for k in range(n):
        if k == n_tare:
            est.finish_tare()
        mass[k] = est.update(q[k], qdot[k], ft[k])
        com[k] = est.com
    return mass, com


def _worst(values: NDArray[np.float64], t: NDArray[np.float64], mask: NDArray[np.bool_]) -> tuple[float, float]:
    """Largest value in the window and its time [s] (NaN, NaN for an empty window)."""
    if not mask.any():
        return math.nan, math.nan
    idx = np.flatnonzero(mask)
    i = idx[int(np.argmax(values[idx]))]
    return float(values[i]), float(t[i])


def evaluate_load(log: dict[str, NDArray[Any]], config: Scenario) -> dict[str, Any]:
    """Mass and CoM errors of the estimator, with and without the momentum correction.

    Keys (``static_`` for the formula without momentum rates): ``lift_off_s``, ``lift_end_s``;
    ``mass_error_lift_max_pct`` and ``..._at_s`` (worst |error| from lift-off to the end of the
    lift); ``mass_error_settled_max_pct``, ``load_com_error_settled_max_m`` and their times (from
    :data:`SETTLED_AFTER_S` after lift-off to the end of the log); ``load_com_true_m``,
    ``load_com_estimate_m`` (x, y, last tick) and ``load_com_error_m`` (their distance).
    """
    t = log["t"].astype(float)
    true_mass = float(config.object.mass)
    truth = true_load_com(log, config)[:, :2]
    lift = lift_off_index(log, config)
    phases = [str(p) for p in log["phases"]]
    lifting = np.flatnonzero(log["phase"] == phases.index("lift")) if "lift" in phases else np.zeros(0, int)
    out: dict[str, Any] = {"mass_true_kg": true_mass}
    if lift is None:
        out["lift_off_s"] = math.nan
        return out
    lift_end = int(lifting[-1]) if len(lifting) else len(t) - 1
    out["lift_off_s"], out["lift_end_s"] = float(t[lift]), float(t[lift_end])
    in_lift = (np.arange(len(t)) >= lift) & (np.arange(len(t)) <= lift_end)
    settled = t >= t[lift] + SETTLED_AFTER_S
    for prefix, momentum in (("", True), ("static_", False)):
        mass, com = replay_load_estimates(log, config, momentum=momentum)
        mass_err = 100.0 * np.abs(mass - true_mass) / true_mass
        com_err = np.linalg.norm(com - truth, axis=1)
        out[f"{prefix}mass_error_lift_max_pct"], out[f"{prefix}mass_error_lift_max_at_s"] = _worst(mass_err, t, in_lift)
        out[f"{prefix}mass_error_settled_max_pct"], out[f"{prefix}mass_error_settled_max_at_s"] = _worst(
            mass_err, t, settled)
        out[f"{prefix}load_com_error_settled_max_m"], out[f"{prefix}load_com_error_settled_max_at_s"] = _worst(
            com_err, t, settled)
        out[f"{prefix}mass_estimate_kg"] = float(mass[-1])
        out[f"{prefix}load_com_estimate_m"] = [float(v) for v in com[-1]]
        out[f"{prefix}load_com_error_m"] = float(com_err[-1])
    out["load_com_true_m"] = [float(v) for v in truth[-1]]
    return out


def zmp_y_margin(zmp: NDArray[np.float64], radius: float) -> NDArray[np.float64]:
    """Sideways margin of the ZMP [m]: the support disk's half-width in y less the ZMP's |y|, r − |y|.

    The x direction has its own margin (the radial ``zmp_margin_min_m``): near the front rim, where
    the reach puts the ZMP, the distance along y to the rim is small whatever y does.
    """
    return radius - np.abs(zmp[:, 1])


def load_summary(log: dict[str, NDArray[Any]], config: Scenario) -> dict[str, Any]:
    """The summary.json keys of issue 19, from the logged channels.

    ``load_com_true_m``, ``load_com_estimate_m`` (x, y, last tick) and ``load_com_error_m`` (their
    distance); ``mass_error_lift_max_pct`` and ``..._at_s``: the worst error of the load estimator's
    mass (``load_mass_estimate``) from lift-off to the end of the lift, ``controller_mass_error_...``
    the same of the mass the controller used (``mass_estimate``: the paper's F_z formula unless
    ``estimator.momentum``); ``zmp_y_margin_min_m``:
    the least sideways margin r − |y| of the F/T ZMP (low-passed as the balance guard does).
    """
    out: dict[str, Any] = {}
    t = log["t"].astype(float)
    dt = config.simulation.timestep
    zmp = log["zmp_ft"].astype(float)
    ok = np.isfinite(zmp).all(axis=1)
    if ok.any():
        smooth = np.stack([lowpass(zmp[ok, i], dt, config.safety.balance.zmp_filter_s) for i in range(2)], 1)
        out["zmp_y_margin_min_m"] = float(np.min(zmp_y_margin(smooth, config.plate.radius)))
    else:
        out["zmp_y_margin_min_m"] = math.nan
    if not config.object.present or not len(t):
        return out
    truth = true_load_com(log, config)[-1, :2]
    out["load_com_true_m"] = [float(v) for v in truth]
    if "load_com_estimate" in log and np.isfinite(log["load_com_estimate"][-1]).all():
        est = log["load_com_estimate"][-1].astype(float)
        out["load_com_estimate_m"] = [float(v) for v in est]
        out["load_com_error_m"] = float(np.linalg.norm(est - truth))
    else:
        out["load_com_estimate_m"], out["load_com_error_m"] = [math.nan, math.nan], math.nan
    lift = lift_off_index(log, config)
    phases = [str(p) for p in log.get("phases", [])]
    lifting = np.flatnonzero(log["phase"] == phases.index("lift")) if "lift" in phases else np.zeros(0, int)
    if lift is None or not len(lifting):
        out["mass_error_lift_max_pct"], out["mass_error_lift_max_at_s"] = math.nan, math.nan
        out["controller_mass_error_lift_max_pct"], out["controller_mass_error_lift_max_at_s"] = math.nan, math.nan
        return out
    window = (np.arange(len(t)) >= lift) & (np.arange(len(t)) <= lifting[-1])
    true_mass = float(config.object.mass)
    channels = (("mass_error_lift_max", "load_mass_estimate"), ("controller_mass_error_lift_max", "mass_estimate"))
    for key, channel in channels:
        if channel in log:
            estimate = log[channel].astype(float)
            error = 100.0 * np.abs(estimate - true_mass) / true_mass
            out[f"{key}_pct"], out[f"{key}_at_s"] = _worst(error, t, window)
    return out
