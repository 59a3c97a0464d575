"""The figures of a robot-experiment run (paper Sec. 5, Table 2), in the style of Figs. 10 and 11.

:func:`write_experiment_figures` adds two PNGs to the run folder of a friction study
(:func:`heavylift.analysis.friction_metrics.is_friction_study`: the ``experiment`` scenario and its
variants):

``fig10_palm_com.png``
    Fig. 10: the right palm's x, y, z and the robot CoM's x and z against time, desired dashed and
    actual solid; the friction-held ticks (:mod:`heavylift.analysis.friction_metrics`) shaded red on the
    CoM x panel, the time the gripper is commanded closed shaded green on the palm panels.
``fig11_com_vs_xobj.png``
    Fig. 11: robot CoM x against the object's x (the palms' midpoint) over the eq. 4 reference
    curves of the BPB planner for no object and for the true object mass; friction-held ticks
    marked red.

Same conventions as :mod:`heavylift.reports.run_plots` (whose helpers it uses): desired dashed,
actual solid, the CoM black (actual) and orange (desired), phase boundaries thin grey lines.
"""

from __future__ import annotations

from collections.abc import Mapping

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.transforms import blended_transform_factory
from numpy.typing import NDArray

from heavylift.analysis.friction_metrics import (
    ERROR_FLOOR_M,
    friction_held,
    is_friction_study,
    pitch_joints,
    robot_of_config,
)
from heavylift.core.planning.com_planners import compensated_reference
from heavylift.reports.figures import save_atomically
from heavylift.reports.plot_style import (
    ACTUAL_LS,
    BOUNDARY,
    COM_ACTUAL,
    COM_DESIRED,
    COM_REFERENCE,
    DESIRED_LS,
    DPI,
    channel,
    decorate_time_axes,
    phase_segments,
    plot_line,
    robot_mass,
    time_axis,
)
from heavylift.scenario.schema import Scenario

__all__ = ["held_mask", "is_friction_study", "write_experiment_figures", "write_friction_comparison"]

FIGSIZE = (9.0, 8.0)
RIGHT_PALM = "tab:red"
HELD_COLOUR = "tab:red"
GRIP_COLOUR = "tab:green"


def _start_of_motion(config: Scenario) -> float:
    """End of the first task segment (the settle) [s]."""
    from heavylift.analysis.metrics import plan_duration, task_start_times

    starts = task_start_times(config)
    return starts[1] if len(starts) > 1 else plan_duration(config)


def held_mask(log: dict[str, NDArray[Any]], config: Scenario) -> NDArray[np.bool_]:
    """The friction-held ticks of a run (all False if the log lacks the channels)."""
    n = len(log.get("t", []))
    try:
        return friction_held(log, float(config.friction.stribeck_velocity), _start_of_motion(config),
                             pitch_joints(robot_of_config(config)))
    except (KeyError, IndexError, TypeError, ValueError):
        return np.zeros(n, dtype=bool)


def _shade(ax: Axes, t: NDArray[np.float64], mask: NDArray[np.bool_], colour: str, label: str | None,
           alpha: float) -> None:
    if not mask.any():
        return
    trans = blended_transform_factory(ax.transData, ax.transAxes)
    ax.fill_between(t, 0.0, 1.0, where=mask, transform=trans, color=colour, alpha=alpha, lw=0,
                    zorder=0, label=label, step="mid")


def _fig10(log: dict[str, NDArray[Any]], config: Scenario, held: NDArray[np.bool_]) -> Figure:
    t = channel(log, "t", len(log.get("t", [])))
    n = len(t)
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = list(fig.subplots(5, 1, sharex=True, height_ratios=(1, 1, 1, 1.5, 1)))
    closed = channel(log, "grip", n) == 1
    for k, (ax, coord) in enumerate(zip(axes[:3], "xyz")):
        plot_line(ax, t, channel(log, "palm_target", n, 1, k), "right palm desired", color=RIGHT_PALM,
              ls=DESIRED_LS, lw=1.6)
        plot_line(ax, t, channel(log, "palm", n, 1, k), "right palm actual", color=RIGHT_PALM, ls=ACTUAL_LS, lw=1.0)
        _shade(ax, t, closed, GRIP_COLOUR, "gripper closed" if k == 0 else None, 0.10)
        ax.set_ylabel(f"right palm {coord} [m]")
    ax_x, ax_z = axes[3], axes[4]
    plot_line(ax_x, t, channel(log, "com_reference_x", n), r"reference $x_{ref}$ (eq. 4)", color=COM_REFERENCE,
          ls=":", lw=1.2)
    plot_line(ax_x, t, channel(log, "com_desired", n, 0), r"desired $x_d$ (eq. 6)", color=COM_DESIRED,
          ls=DESIRED_LS, lw=1.6)
    plot_line(ax_x, t, channel(log, "com", n, 0), "actual", color=COM_ACTUAL, ls=ACTUAL_LS, lw=1.0)
    held_s = float(held.sum() * np.median(np.diff(t))) if n > 1 else 0.0
    _shade(ax_x, t, held, HELD_COLOUR, f"friction-held ({held_s:.1f} s): trunk pitch joints\n"
           f"below breakaway, |x_d − x| > {ERROR_FLOOR_M * 1000:g} mm", 0.18)
    ax_x.set_ylabel("robot CoM x [m]")
    plot_line(ax_z, t, channel(log, "com_desired", n, 2), r"desired $z_d$ (eq. 7)", color=COM_DESIRED,
          ls=DESIRED_LS, lw=1.6)
    plot_line(ax_z, t, channel(log, "com", n, 2), "actual", color=COM_ACTUAL, ls=ACTUAL_LS, lw=1.0)
    ax_z.set_ylabel("robot CoM z [m]")
    ax_z.set_xlabel("time [s]")
    decorate_time_axes(axes, phase_segments(log, t), time_axis(t, config))
    for ax in (axes[0], ax_x, ax_z):
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5, frameon=False, borderaxespad=0.0)
    fig.suptitle(f"Paper Fig. 10: right end-effector and CoM against time\n{_title(config)}", fontsize=11)
    return fig


def _fig11(log: dict[str, NDArray[Any]], config: Scenario, held: NDArray[np.bool_]) -> Figure:
    n = len(log.get("t", []))
    x_obj = channel(log, "x_obj", n)
    actual = channel(log, "com", n, 0)
    desired = channel(log, "com_desired", n, 0)
    fig = Figure(figsize=(9.0, 6.5), dpi=DPI, layout="constrained")
    ax = fig.subplots()
    finite = x_obj[np.isfinite(x_obj)]
    x_lo = min(0.0, float(finite.min())) if finite.size else 0.0
    x_hi = max(0.8, float(finite.max()) + 0.1) if finite.size else 1.0
    curve_x = np.linspace(x_lo, x_hi, 801)
    planner = config.planner.build()
    if planner is not None:
        m_true = config.object.mass
        for m_obj, colour in ((0.0, "tab:blue"), (m_true, "tab:red")):
            ax.plot(curve_x, compensated_reference(planner.x_target(curve_x), curve_x, m_obj, robot_mass(config)),
                    color=colour, lw=2.2, alpha=0.55, label=f"CoM planner (M = {m_obj:g} kg), eq. 4")
    ax.plot(x_obj, desired, color=COM_DESIRED, ls=DESIRED_LS, lw=1.6, label="desired robot CoM $x_d$")
    ax.plot(x_obj, actual, color=COM_ACTUAL, ls=ACTUAL_LS, lw=1.0, label="actual robot CoM")
    if held.any():
        ax.plot(x_obj[held], actual[held], ".", ms=2.5, color=HELD_COLOUR, alpha=0.5, label="friction-held ticks")
    radius = config.plate.radius
    if math.isfinite(radius):
        ax.axhline(radius, label=f"support boundary ±{radius:g} m", **BOUNDARY)
        ax.axhline(-radius, **BOUNDARY)
    ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    ax.set_xlim(x_lo, x_hi)
    ax.set_xlabel(r"object position $x_{obj}$ (palm midpoint) [m]")
    ax.set_ylabel(r"robot CoM $x^{(r)}_{com}$ [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower right", fontsize=8.5, framealpha=0.9)
    fig.suptitle(f"Paper Fig. 11: BPB CoM planner during the pick-up\n{_title(config)}", fontsize=11)
    return fig


def _title(config: Scenario) -> str:
    friction = config.friction.enabled
    compensation = config.friction_compensation.enabled
    state = ("joint friction on" if friction else "no joint friction") + (
        ", friction compensation on" if compensation else ", no friction compensation")
    return f"scenario '{config.name}', {config.object.mass:g} kg object, {state}"


def write_friction_comparison(path: Path, runs: list[tuple[str, dict[str, np.ndarray], Scenario]]) -> Path:
    """One figure comparing runs (label, log, config) of the experiment: CoM x against time and
    the CoM x error with each run's friction-held ticks, e.g. with and without compensation."""
    fig = Figure(figsize=(9.0, 6.5), dpi=DPI, layout="constrained")
    ax_x, ax_e = fig.subplots(2, 1, sharex=True, height_ratios=(1.3, 1))
    colours = ("tab:red", "tab:blue", "tab:green", "tab:purple")
    t_ref = None
    for k, (label, log, config) in enumerate(runs):
        colour = colours[k % len(colours)]
        t = channel(log, "t", len(log.get("t", [])))
        n = len(t)
        error = 1000.0 * (channel(log, "com_desired", n, 0) - channel(log, "com", n, 0))
        held = held_mask(log, config)
        if k == 0:
            plot_line(ax_x, t, channel(log, "com_desired", n, 0), r"desired $x_d$ (eq. 6)", color=COM_DESIRED,
                  ls=DESIRED_LS, lw=1.8)
            t_ref = (t, log, config)
        plot_line(ax_x, t, channel(log, "com", n, 0), f"actual, {label}", color=colour, lw=1.0)
        mean = float(np.abs(error[held]).mean()) if held.any() else math.nan
        ax_e.plot(t, error, color=colour, lw=0.9, label=f"{label}: mean |error| where held {mean:.1f} mm")
        masked = np.where(held, error, np.nan)
        ax_e.plot(t, masked, color=colour, lw=3.0, alpha=0.35)
    ax_e.axhline(0.0, color="0.5", lw=0.6)
    lo, hi = ax_e.get_ylim()
    ax_e.set_ylim(lo, hi + 0.45 * (hi - lo))  # room for the legend above the curves
    ax_x.set_ylabel("robot CoM x [m]")
    ax_e.set_ylabel(r"CoM x error $x_d - x$ [mm]")
    ax_e.set_xlabel("time [s]")
    ax_e.plot([], [], color="0.4", lw=3.0, alpha=0.35, label="friction-held ticks (thick)")
    if t_ref is not None:
        t, log, config = t_ref
        decorate_time_axes([ax_x, ax_e], phase_segments(log, t), time_axis(t, config))
    ax_x.legend(loc="upper right", fontsize=8, framealpha=0.9)
    ax_e.legend(loc="upper right", fontsize=7.5, framealpha=0.9)
    fig.suptitle("CoM lag where joint friction holds the trunk (paper Sec. 5.2, Figs. 10–11)", fontsize=11)
    return save_atomically(fig, Path(path))


def write_experiment_figures(out_dir: Path, log: dict[str, np.ndarray], config: Scenario,
                             summary: Mapping[str, Any] | None = None) -> list[Path]:
    """Write ``fig10_palm_com.png`` and ``fig11_com_vs_xobj.png`` into ``out_dir``; returns their paths."""
    out_dir = Path(out_dir)
    held = held_mask(log, config)
    return [
        save_atomically(_fig10(log, config, held), out_dir / "fig10_palm_com.png"),
        save_atomically(_fig11(log, config, held), out_dir / "fig11_com_vs_xobj.png"),
    ]
