"""What a run achieved: the numbers of ``summary.json``, computed from the log."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.analysis.controller_metrics import controller_metrics, mean_or_nan, tick_statistics
from heavylift.analysis.friction_metrics import friction_summary, is_friction_study
from heavylift.analysis.load_eval import load_summary
from heavylift.analysis.support_metrics import (  # re-exported: a run's support and tipping numbers
    lowpass as lowpass,
    rim_lift_mm as rim_lift_mm,
    support_margins as support_margins,
    support_reach as support_reach,
    zmp_from_com_log as zmp_from_com_log,
)
from heavylift.analysis.torque import consumed_torque_per_tick, torque_limit_share
from heavylift.core.planning.sequencer import SIDES, TaskSequencer
from heavylift.scenario.schema import Scenario
from heavylift.sim.factories import support_of
from heavylift.sim.feet import feet_layout, sole_lift_mm
from heavylift.sim.runner import RunResult

#: The circle test's "near the origin" and "far side" (issue 5): palms' midpoint x below / above [m],
#: for the paper's circle (x_c 0.5 m, diameter 0.5 m); any circle: :func:`near_far_x`.
NEAR_X_M = 0.35
FAR_X_M = 0.65
#: "near"/"far": the palms' midpoint x more than this many diameters before/beyond the circle's
#: centre [−]; 0.5 ∓ 0.3·0.5 is NEAR_X_M and FAR_X_M exactly (in binary floating point too).
NEAR_FAR_DIAMETERS = 0.3


def _phase_start(result: RunResult, phase: str) -> float:
    return next((t for t, name in result.phase_starts if name == phase), math.nan)


def plan_sequencer(config: Scenario) -> TaskSequencer:
    """The run's task sequencer (the run builds the same one): the one source of segment timing.

    The palms' start positions do not change any segment's timing, so they are taken at 0 here.
    """
    from heavylift.sim.factories import build_segments

    start = {side: np.zeros(3) for side in SIDES}
    return TaskSequencer(build_segments(config, start), start)


def task_start_times(config: Scenario) -> list[float]:
    """Start time of every task of a resolved scenario [s], as the sequencer chains them."""
    return [t for t, _ in plan_sequencer(config).phase_starts()]


def plan_duration(config: Scenario) -> float:
    """The plan's length [s], as the sequencer chains its tasks (moves, holds, circles with their ramps)."""
    return float(plan_sequencer(config).duration)


def circle_windows(config: Scenario,
                   phase_starts: list[tuple[float, str]] | None = None) -> list[tuple[float, float]]:
    """(start, end) [s] of the full-speed turns of every circle segment: after the smooth start,
    before the smooth stop. ``phase_starts`` holds one entry per task, in the config's order
    (default: :func:`task_start_times`)."""
    if phase_starts is None:
        phase_starts = plan_sequencer(config).phase_starts()
    windows = []
    for task, (start, _) in zip(config.tasks, phase_starts):
        circle = task.circle
        if circle is not None:
            begin = start + circle.ramp
            windows.append((begin, begin + circle.period * circle.turns))
    return windows


def near_far_x(config: Scenario) -> tuple[float, float]:
    """The palms' midpoint x [m] below which a tick is "near" and above which "far": the first
    circle's centre x_c ∓ :data:`NEAR_FAR_DIAMETERS` · diameter (so a robot-scaled circle,
    ``circle_g1``, is split as the paper's is); (NEAR_X_M, FAR_X_M) with no circle."""
    for task in config.tasks:
        if task.circle is not None:
            c = task.circle
            return c.x - NEAR_FAR_DIAMETERS * c.diameter, c.x + NEAR_FAR_DIAMETERS * c.diameter
    return NEAR_X_M, FAR_X_M


def circle_metrics(log: dict[str, NDArray[Any]], windows: list[tuple[float, float]],
                   joint_names: tuple[str, ...],
                   near_far: tuple[float, float] = (NEAR_X_M, FAR_X_M)) -> dict[str, Any]:
    """The circle test's numbers (paper Figs. 4 and 5), over the ticks inside ``windows``.

    Consumed torque is Σ_i τ_i² (:mod:`heavylift.analysis.torque`) over the (saturated) torques of a tick [N²·m²], as
    in Fig. 5; "near" and "far" are the ticks whose actual palms' midpoint x (plant) is below
    ``near_far[0]`` or above ``near_far[1]`` (:func:`near_far_x`; default :data:`NEAR_X_M`,
    :data:`FAR_X_M`, the paper's circle). Tracking errors are RMS over ticks: the palm
    error is the 3D distance between actual (plant) and desired palm, over both hands [m]; the
    CoM error is the x–z distance between the desired (eqs. 6–7) and the actual robot CoM [m].
    ``joint_names``: the run's robot's mapped joints, in the paper's order (the per-joint keys).
    """
    t = log["t"].astype(float)
    inside = np.zeros(len(t), dtype=bool)
    for begin, end in windows:
        inside |= (t >= begin) & (t <= end)
    tau = log["tau"][inside].astype(float)
    tau2_joint = tau**2
    tau2 = consumed_torque_per_tick(tau)
    palm = log["palm"][inside].astype(float)
    x_mid = palm[:, :, 0].mean(axis=1)
    near, far = x_mid < near_far[0], x_mid > near_far[1]
    palm_err = np.linalg.norm(palm - log["palm_target"][inside].astype(float), axis=2)
    com = log["com"][inside].astype(float)
    com_err = np.linalg.norm((log["com_desired"][inside].astype(float) - com)[:, [0, 2]], axis=1)
    empty = not inside.any()

    def by_joint(mask: NDArray[np.bool_]) -> dict[str, float]:
        return {name: mean_or_nan(tau2_joint[mask, j]) for j, name in enumerate(joint_names)}

    return {
        "circle_time_s": float(inside.sum() * np.median(np.diff(t))) if len(t) > 1 else 0.0,
        "tau2_mean_Nm2": mean_or_nan(tau2),
        "tau2_near_Nm2": mean_or_nan(tau2[near]),
        "tau2_far_Nm2": mean_or_nan(tau2[far]),
        "tau2_min_Nm2": math.nan if empty else float(tau2.min()),
        "tau2_max_Nm2": math.nan if empty else float(tau2.max()),
        "track_err_rms_m": math.nan if empty else float(np.sqrt(np.mean(palm_err**2))),
        "track_err_max_m": math.nan if empty else float(palm_err.max()),
        "com_err_rms_m": math.nan if empty else float(np.sqrt(np.mean(com_err**2))),
        "circle_com_x_min_m": math.nan if empty else float(com[:, 0].min()),
        "circle_com_x_max_m": math.nan if empty else float(com[:, 0].max()),
        "circle_com_z_min_m": math.nan if empty else float(com[:, 2].min()),
        "circle_com_z_max_m": math.nan if empty else float(com[:, 2].max()),
        "tau2_near_by_joint_Nm2": by_joint(near),
        "tau2_far_by_joint_Nm2": by_joint(far),
    }


def lift_target(config: Scenario, start: dict[str, NDArray[np.float64]]) -> NDArray[np.float64] | None:
    """Where the task takes the object's centre: the palms' midpoint at the end of the last ``lift``
    move, less the grip offset (:func:`grip_offset`) [m] (None when the task has no lift move).
    ``start``: the palm positions at t = 0 [m]."""
    from heavylift.sim.factories import build_segments

    segments = build_segments(config, start)
    lifts = [seg for seg in segments if seg.phase == "lift" and seg.left is not None and seg.move > 0]
    if not lifts:
        return None
    last = lifts[-1]
    return 0.5 * (np.array(last.left) + np.array(last.right)) - grip_offset(config)


def grip_offset(config: Scenario) -> NDArray[np.float64]:
    """Where the palms grip, from the object's centre: the midpoint of the palm targets of the last
    object-frame task before the first ``lift`` (the squeeze; the box is assumed not to turn in the
    palms) [m]. Zero for Table 1's box gripped at its centre; (−0.10, 0, 0) for
    ``pickup_offset_long``'s box held near its end. Object-frame lift targets (the robot profiles'
    pick-ups, docs/robot-mapping.md) say where the box goes, not where it is held."""
    first_lift = next((i for i, task in enumerate(config.tasks) if task.phase == "lift"), len(config.tasks))
    framed = [(task.left, task.right) for task in config.tasks[:first_lift]
              if task.frame == "object" and task.left is not None and task.right is not None]
    if not framed:
        return np.zeros(3)
    mid = 0.5 * (np.asarray(framed[-1][0], dtype=float) + np.asarray(framed[-1][1], dtype=float))
    return mid


def summarize(result: RunResult) -> dict[str, Any]:
    """The summary.json of a run (keys as in the pick-up issue, plus a few more)."""
    config = result.config
    log = result.log.arrays()
    t = log["t"]
    region = support_of(config)
    radius = config.plate.radius
    tilt = log["plate_tilt"].astype(float)
    max_tilt = float(np.nanmax(tilt)) if len(tilt) else math.nan
    tipped = bool(max_tilt >= config.success.max_tilt_deg)
    zmp = log["zmp_ft"].astype(float)
    valid = np.isfinite(zmp).all(axis=1)
    margin_raw = support_margins(region, zmp[valid])
    # the balance guard's view: the F/T ZMP margin low-passed as it filters it (heavylift.core.safety.zmp_watch);
    # one sample of 3 N F/T noise moves the ZMP by ~4 mm
    margin = lowpass(margin_raw, config.simulation.timestep, config.safety.balance.zmp_filter_s)
    layout = result.scene.spec.layout()
    if region.kind == "feet" and layout.built is not None:
        # on feet the logged 'plate' pose is the base's; a sole leaving the floor is the tipping
        rim = sole_lift_mm(log["plate_pos"], log["plate_quat"], feet_layout(layout.built))
    else:
        rim = rim_lift_mm(log["plate_pos"], log["plate_quat"], radius, config.plate.thickness)
    rim_max = float(np.nanmax(rim)) if len(rim) else math.nan
    if region.kind == "feet":
        tipped = tipped or bool(rim_max > config.success.max_rim_lift_mm)
    summary: dict[str, Any] = {
        "scenario": config.name,
        "planner": config.planner.kind,
        "seed": config.seed,
        "robot": result.scene.spec.layout().name,
        "support": region.kind,
        "success": False,
        "tipped": tipped,
        "stopped_early": result.stopped_early,
        "max_plate_tilt_deg": max_tilt,
        # the plate's radius; for a polygon the distance from its centre to its front edge
        "support_radius_m": support_reach(region),
        "zmp_x_peak_m": float(np.max(zmp[valid, 0])) if valid.any() else math.nan,
        "zmp_margin_min_m": float(np.min(margin)) if valid.any() else math.nan,
        "zmp_margin_min_raw_m": float(np.min(margin_raw)) if valid.any() else math.nan,
        # on feet: the highest sole corner's rise off the floor (a sole leaving it: tipped)
        "rim_lift_max_mm": rim_max,
        "rocked": bool(rim_max > config.success.max_rim_lift_mm),
        "torque_limit_ticks_pct": torque_limit_share(
            log["tau"], np.abs(result.scene.model.actuator_ctrlrange[result.scene.actuator_idx]).max(axis=1)),
        "mass_true_kg": config.object.mass if config.object.present else 0.0,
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
    summary["floor_cop_margin_min_m"] = (float(np.min(support_margins(region, contact[cvalid])))
                                         if cvalid.any() else math.nan)
    if config.object.present and len(t):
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
        summary["mass_error_pct"] = (100.0 * (summary["mass_estimate_kg"] - summary["mass_true_kg"])
                                     / summary["mass_true_kg"])
        # the task's own goal: the object at the last lift target, whatever height it started from
        target = lift_target(config, {side: log["palm_target"][0, i].astype(float)
                                      for i, side in enumerate(("left", "right"))})
        reached = True
        if target is not None:
            error = float(np.linalg.norm(obj[-1] - target))
            summary["object_target_m"] = [float(v) for v in target]
            summary["object_target_error_m"] = error
            reached = error <= config.success.target_tolerance_m
        summary["object_at_target"] = reached
        summary["success"] = bool(
            reached and lift >= config.success.min_lift_m and held and not tipped and not result.stopped_early
        )
    else:
        summary["success"] = bool(not tipped and not result.stopped_early)
    windows = circle_windows(config, result.phase_starts)
    if windows:
        summary.update(circle_metrics(log, windows, result.scene.spec.layout().joint_names, near_far_x(config)))
        # the circle's task is its turns: a run that ended before them (fall, safe state) failed
        summary["circle_complete"] = bool(len(t) and t[-1] >= max(end for _, end in windows) - 1e-9)
        summary["success"] = bool(summary["success"] and summary["circle_complete"])
    if is_friction_study(config) and len(t):  # the Table 2 experiment: CoM lag where friction holds
        start_s = result.phase_starts[min(1, len(result.phase_starts) - 1)][0]
        summary.update(friction_summary(log, config, start_s=start_s))
    summary.update(load_summary(dict(log, phases=np.array(result.log.phases)), config))
    summary.update(controller_metrics(log, result.log.phases))
    add_safety_summary(summary, result, log)
    add_controller_summary(summary, result)
    if result.realtime is not None:  # heavylift run --realtime: deadlines and tick latencies
        summary["realtime"] = result.realtime
    return summary


def add_controller_summary(summary: dict[str, Any], result: RunResult) -> None:
    """``controller`` (jt or qp), the QP's solver keys (null for eq. 8 runs) and the controller
    tick's median and p99 [µs] (:func:`heavylift.analysis.controller_metrics.tick_statistics`)."""
    stats = result.controller_stats or {}
    summary["controller"] = result.config.controller.kind
    for key in ("qp_solver", "qp_solve_failures", "qp_relaxed_solves", "qp_solve_us"):
        summary[key] = stats.get(key)
    summary["controller_tick_us"] = tick_statistics(result.controller_step_us)


#: Downward speed of the object that only a fall reaches (planned and abort moves stay below) [m/s].
FALL_SPEED = 0.3
#: A fall of the object's centre beyond this is a drop [m].
DROP_HEIGHT = 0.05


def object_drop(z: NDArray[np.float64], dt: float) -> float:
    """Largest fall of the object [m]: the descent over each spell of downward motion that
    reaches :data:`FALL_SPEED`, from where it began to move down (> 0.05 m/s) to where it stopped."""
    if len(z) < 3:
        return 0.0
    v = np.gradient(z, dt)
    moving = v < -0.05
    worst = 0.0
    edges = np.flatnonzero(np.diff(np.concatenate(([0], moving.astype(np.int8), [0]))))
    for begin, end in zip(edges[::2], edges[1::2]):
        if np.min(v[begin:end]) < -FALL_SPEED:
            worst = max(worst, float(z[begin] - z[end - 1]))
    return worst


def add_safety_summary(summary: dict[str, Any], result: RunResult, log: dict[str, NDArray[Any]]) -> None:
    """The safety layer's keys (heavylift.core.safety): ``faults``, ``reason``, ``aborted``, drops.

    Any fault or abort makes the run a failure; ``reason`` says why a run failed (None if it
    succeeded): the first fault or the abort's cause, else what the task missed.
    """
    outcome = result.safety
    faults = [f.as_dict() for f in outcome.faults] if outcome is not None else []
    aborted = bool(outcome is not None and outcome.aborted)
    summary["faults"] = faults
    summary["faults_injected"] = [{"fault": f.label, "start_s": f.start, "detected_as": f.detected_as,
                                   "description": f.describe()} for f in (outcome.injected if outcome else [])]
    summary["aborted"] = aborted
    if outcome is not None:
        summary["torque_rate_limited_ticks"] = outcome.rate_limited_ticks
        summary["guard_margin_min_m"] = outcome.guard_margin_min
        summary["guard_zmp_margin_min_m"] = outcome.zmp_watch_margin_min
        summary["guard_plan_lag_s"] = outcome.plan_lag_s
        summary["guard_slowed_s"] = outcome.slowed_s
        summary["guard_paused_s"] = outcome.paused_s
        summary["ft_load_steps"] = outcome.load_steps
        summary["lift_check"] = outcome.lift_check
    if result.config.object.present and len(log["t"]):
        drop = object_drop(log["object_pos"][:, 2].astype(float), result.config.simulation.timestep)
        summary["object_drop_m"] = drop
        summary["dropped"] = bool(drop > DROP_HEIGHT)
    summary["success"] = bool(summary["success"] and not faults and not aborted)
    reason = outcome.reason if outcome is not None else None
    if reason is None and not summary["success"]:
        if summary["tipped"] or summary["stopped_early"]:
            reason = f"the plate tipped (max tilt {summary['max_plate_tilt_deg']:.1f} deg)"
        elif summary.get("dropped"):
            reason = f"the object fell {summary['object_drop_m']:.2f} m"
        elif summary.get("object_at_target") is False:
            reason = (f"the object ended {summary['object_target_error_m']:.3f} m from its lift target "
                      f"(tolerance {result.config.success.target_tolerance_m} m)")
        elif summary.get("object_lift_m", math.inf) < result.config.success.min_lift_m:
            reason = (f"the object rose only {summary['object_lift_m']:.3f} m "
                      f"of {result.config.success.min_lift_m} m")
        elif summary.get("held_at_end") is False:
            reason = "the object was not held between the palms at the end"
        elif summary.get("circle_complete") is False:
            reason = "the circle was not completed"
        else:
            reason = "the task was not completed"
    summary["reason"] = reason
