"""The figures of one run's folder, drawn in the style of the paper's Figs. 7 and 8.

:func:`write_run_figures` turns a run log (the channels of :data:`heavylift.io.runlog.CHANNELS`)
into three PNGs:

``fig7_palms.png``
    Palm x, y, z of both hands against time, desired dashed and actual solid.
``fig7_zmp_com.png``
    The lower plots of Fig. 7: (a) ZMP x (F/T sensor, floor contacts, eq. 5), (b) robot CoM x
    (reference of eq. 4, desired of eq. 6, actual), (c) the estimated object mass, (d) the
    plate's tilt.
``fig8_com_vs_xobj.png``
    Fig. 8: robot CoM x against the object's x along the run, over the eq. 4 reference curves
    for no object and for the true object mass.

Conventions shared by all three: desired quantities are dashed, actual ones solid; the robot
CoM is black (actual) and orange (desired) wherever it appears; phase boundaries are thin grey
vertical lines. Channels that are entirely NaN (e.g. ``com_desired`` with planner ``none``) are
left out and said so in the legend; a run that stopped before the end of its task list keeps
the planned time axis and marks where it stopped.

Drawn with :class:`matplotlib.figure.Figure` on the Agg canvas (no pyplot global state, no
display needed). Each PNG is written under a temporary name in the output folder and renamed,
so a crash never leaves a half-written file under the final name.
"""

from __future__ import annotations

from collections.abc import Mapping

import math
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from numpy.typing import NDArray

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
    FIGSIZE,
    MASS_COLOUR,
    MINUS,
    PALM_COLOURS,
    PALM_NAMES,
    TILT_COLOUR,
    ZMP_CONTACT,
    ZMP_FT,
    channel,
    decorate_time_axes,
    has_data,
    no_data,
    phase_segments,
    plot_line,
    robot_mass,
    time_axis,
)
from heavylift.scenario.schema import Scenario

__all__ = ["fig7_palms", "fig7_zmp_com", "fig8_com_vs_xobj", "write_run_figures"]


"""m_rob of the shipped robot [kg] (docs/design.md, "The robot"), used for the eq. 4 reference curves."""


ZMP_EQ5 = "tab:blue"


def _fmt_value(value: Any) -> str | None:
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            return "n/a"
        return f"{v:.3g}".replace("-", MINUS)
    if isinstance(value, str) and len(value) <= 24:
        return value
    return None


# Summary keys shown first in the text box (if present), with their display names.
_SUMMARY_KEYS = (
    ("success", "success"),
    ("stopped_early", "stopped early"),
    ("tipped", "tipped"),
    ("zmp_x_peak_m", "ZMP x peak [m]"),
    ("zmp_contact_x_peak_m", "contact ZMP x peak [m]"),
    ("zmp_margin_min_m", "min ZMP margin [m]"),
    ("com_x_min_m", "CoM x min [m]"),
    ("com_x_final_m", "CoM x final [m]"),
    ("mass_estimate_kg", "mass estimate [kg]"),
    ("mass_true_kg", "true mass [kg]"),
    ("object_lift_m", "object lift [m]"),
    ("max_plate_tilt_deg", "max tilt [deg]"),
)


def _summary_lines(summary: Mapping[str, Any], limit: int = 12) -> list[str]:
    lines: list[str] = []
    shown: set[str] = set()
    for key, label in _SUMMARY_KEYS:
        if key in summary:
            text = _fmt_value(summary[key])
            if text is not None:
                lines.append(f"{label}: {text}")
                shown.add(key)
    # other scalar numbers, if the summary has keys this module does not know
    for key, value in summary.items():
        if len(lines) >= limit:
            break
        if key in shown or key in ("scenario", "planner", "seed", "wall_time_s", "real_time_factor"):
            continue
        if isinstance(value, (bool, int, float, np.number, np.bool_)):
            text = _fmt_value(value)
            if text is not None:
                lines.append(f"{key}: {text}")
    return lines[:limit]


def _radius(config: Scenario) -> float | None:
    r = config.plate.radius
    return r if math.isfinite(r) and r > 0 else None


def support_x_bounds(config: Scenario) -> tuple[float, float] | None:
    """The support region's back and front edge x [m]: ±plate.radius, or the soles' hull's x range."""
    from heavylift.exceptions import HeavyliftError
    from heavylift.sim.factories import support_of

    try:
        region = support_of(config)
    except HeavyliftError:  # a log whose robot cannot be built here: the plate's bounds
        region = None
    if region is not None and region.polygon is not None:
        return float(region.polygon[:, 0].min()), float(region.polygon[:, 0].max())
    radius = _radius(config)
    return None if radius is None else (-radius, radius)


def boundary_label(bounds: tuple[float, float]) -> str:
    lo, hi = bounds
    if lo == -hi:
        return f"support boundary ±{hi:g} m"
    return f"support boundary {lo:+.3f} / {hi:+.3f} m"


def _object_mass(config: Scenario) -> float | None:
    if not config.object.present:
        return None
    m = config.object.mass
    return m if math.isfinite(m) and m >= 0 else None


def _run_title(config: Scenario) -> str:
    return f"scenario '{config.name}', planner {config.planner.kind}"


def fig7_palms(log: dict[str, NDArray[Any]], config: Scenario) -> Figure:
    t = channel(log, "t", len(log.get("t", [])))
    n = len(t)
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    axes = list(fig.subplots(3, 1, sharex=True))
    segments = phase_segments(log, t)
    limits = time_axis(t, config)
    for k, (ax, coord) in enumerate(zip(axes, "xyz")):
        for hand in range(2):
            colour, name = PALM_COLOURS[hand], PALM_NAMES[hand]
            # the left hand drawn wider underneath, so it shows where both hands coincide
            wide = 1.0 if hand else 2.2
            plot_line(ax, t, channel(log, "palm_target", n, hand, k), f"{name} desired",
                  color=colour, ls=DESIRED_LS, lw=0.6 + wide)
            plot_line(ax, t, channel(log, "palm", n, hand, k), f"{name} actual",
                  color=colour, ls=ACTUAL_LS, lw=wide, alpha=0.8 if hand else 0.55)
        ax.set_ylabel(f"palm {coord} [m]")
        if n == 0:
            no_data(ax)
    decorate_time_axes(axes, segments, limits)
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(
        f"Paper Fig. 7 (end-effectors): palm positions, desired (dashed) vs actual (solid)\n"
        f"{_run_title(config)}",
        fontsize=11,
    )
    return fig


def fig7_zmp_com(log: dict[str, NDArray[Any]], config: Scenario, summary: Mapping[str, Any]) -> Figure:
    t = channel(log, "t", len(log.get("t", [])))
    n = len(t)
    bounds = support_x_bounds(config)
    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    grid = fig.add_gridspec(4, 2, height_ratios=(3.0, 3.0, 2.0, 1.6), width_ratios=(4.2, 1.3))
    ax_zmp = fig.add_subplot(grid[0, 0])
    axes = [ax_zmp] + [fig.add_subplot(grid[i, 0], sharex=ax_zmp) for i in (1, 2, 3)]
    ax_zmp, ax_com, ax_mass, ax_tilt = axes
    side = fig.add_subplot(grid[:, 1])
    side.axis("off")
    segments = phase_segments(log, t)
    limits = time_axis(t, config)

    def boundary(ax: Axes) -> None:
        if bounds is None:
            return
        ax.axhline(bounds[1], label=boundary_label(bounds), **BOUNDARY)
        ax.axhline(bounds[0], **BOUNDARY)
        ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)

    # (a) ZMP x
    plot_line(ax_zmp, t, channel(log, "zmp_ft", n, 0), "F/T sensor", color=ZMP_FT, lw=1.2)
    plot_line(ax_zmp, t, channel(log, "zmp_contact", n, 0), "floor contacts", color=ZMP_CONTACT, lw=1.0)
    if "zmp_com" in log:
        plot_line(ax_zmp, t, channel(log, "zmp_com", n, 0), "CoM, eq. 5", color=ZMP_EQ5, lw=0.9, alpha=0.8)
    boundary(ax_zmp)
    ax_zmp.set_ylabel("(a) ZMP x [m]")

    # (b) CoM x
    plot_line(ax_com, t, channel(log, "com_reference_x", n), r"reference $x_{ref}$ (eq. 4)",
          color=COM_REFERENCE, ls=":", lw=1.2)
    plot_line(ax_com, t, channel(log, "com_desired", n, 0), r"desired $x_d$ (eq. 6)",
          color=COM_DESIRED, ls=DESIRED_LS, lw=1.6)
    plot_line(ax_com, t, channel(log, "com", n, 0), "actual", color=COM_ACTUAL, ls=ACTUAL_LS, lw=1.0)
    boundary(ax_com)
    ax_com.set_ylabel("(b) robot CoM x [m]")

    # (c) mass estimate
    plot_line(ax_mass, t, channel(log, "mass_estimate", n), r"estimate $\tilde m_{obj}$",
          color=MASS_COLOUR, lw=1.2)
    m_true = _object_mass(config)
    if m_true is not None:
        ax_mass.axhline(m_true, color="0.25", ls="--", lw=1.0, label=f"true mass {m_true:g} kg")
    ax_mass.set_ylabel("(c) object\nmass [kg]")

    # (d) plate tilt
    tilt = channel(log, "plate_tilt", n)
    peak = float(np.nanmax(tilt)) if has_data(tilt) else math.nan
    tilt_label = f"plate tilt (max {peak:.3g}°)" if math.isfinite(peak) else "plate tilt"
    plot_line(ax_tilt, t, tilt, tilt_label, color=TILT_COLOUR, lw=1.2)
    limit = config.success.max_tilt_deg
    if math.isfinite(peak) and peak > 0.25 * float(limit):
        ax_tilt.axhline(float(limit), color="tab:red", ls="--", lw=1.0, label=f"tip limit {limit:g}°")
    ax_tilt.set_ylabel("(d) plate\ntilt [deg]")
    ax_tilt.set_xlabel("time [s]")

    for ax in axes:
        if n == 0:
            no_data(ax)
        ax.tick_params(labelsize=8)
    for ax in axes[:-1]:
        ax.tick_params(labelbottom=False)
    decorate_time_axes(axes, segments, limits)
    # Legends beside the plots, in the side column, so they never hide a curve.
    y_positions = {}
    for ax in axes:
        handles, labels = ax.get_legend_handles_labels()
        if handles:
            y_positions[ax] = (handles, labels)
    for ax, (handles, labels) in y_positions.items():
        ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7.5,
                  frameon=False, borderaxespad=0.0, handlelength=2.2)

    lines = _summary_lines(summary or {})
    if lines:
        side.text(0.02, 0.0, "run summary\n" + "\n".join(lines), transform=side.transAxes,
                  ha="left", va="bottom", fontsize=7.5, family="monospace",
                  bbox=dict(boxstyle="round,pad=0.4", fc="0.96", ec="0.7"))
    fig.suptitle(f"Paper Fig. 7: dynamic simulation results against time\n{_run_title(config)}",
                 fontsize=11)
    return fig


def fig8_com_vs_xobj(log: dict[str, NDArray[Any]], config: Scenario) -> Figure:
    n = len(log.get("t", []))
    x_obj = channel(log, "x_obj", n)
    com_actual = channel(log, "com", n, 0)
    com_desired = channel(log, "com_desired", n, 0)
    bounds = support_x_bounds(config)
    kind = config.planner.kind
    m_true = _object_mass(config)

    fig = Figure(figsize=FIGSIZE, dpi=DPI, layout="constrained")
    ax = fig.subplots()

    finite_x = x_obj[np.isfinite(x_obj)]
    x_lo = min(0.0, float(finite_x.min())) if finite_x.size else 0.0
    x_hi = max(0.8, float(finite_x.max()) + 0.1) if finite_x.size else 1.2
    curve_x = np.linspace(x_lo, x_hi, 801)

    planner = config.planner.build()
    title_note = ""
    if planner is not None:
        x_t = planner.x_target(curve_x)
        masses = [0.0] + ([m_true] if m_true is not None and m_true > 0 else [])
        for m_obj, colour in zip(masses, ("tab:blue", "tab:red")):
            x_ref = compensated_reference(x_t, curve_x, m_obj, robot_mass(config))
            ax.plot(curve_x, x_ref, color=colour, lw=2.2, alpha=0.55,
                    label=f"CoM planner ($M_{{obj}}$ = {m_obj:g} kg), eq. 4")
        if not config.planner.mass_compensation:
            title_note = " (mass compensation off in this run)"
    else:
        title_note = f"\nno CoM planner (planner '{kind}'), so no reference curves"

    ax.plot(x_obj, com_desired, color=COM_DESIRED, ls=DESIRED_LS, lw=1.6,
            label="desired robot CoM $x_d$" + ("" if has_data(com_desired) else " (not available)"))
    ax.plot(x_obj, com_actual, color=COM_ACTUAL, ls=ACTUAL_LS, lw=1.1,
            label="actual robot CoM" + ("" if has_data(com_actual) else " (not available)"))

    # Start and end of the run on each trajectory.
    for y, colour in ((com_desired, COM_DESIRED), (com_actual, COM_ACTUAL)):
        ok = np.flatnonzero(np.isfinite(x_obj) & np.isfinite(y))
        if ok.size:
            ax.plot(x_obj[ok[0]], y[ok[0]], "o", ms=8, mfc="white", mec=colour, mew=2, zorder=5)
            ax.plot(x_obj[ok[-1]], y[ok[-1]], "s", ms=8, mfc=colour, mec=colour, zorder=5)
    ok = np.flatnonzero(np.isfinite(x_obj) & np.isfinite(com_actual))
    if ok.size:
        ax.annotate("start", (x_obj[ok[0]], com_actual[ok[0]]), xytext=(8, 10),
                    textcoords="offset points", fontsize=9)
        ax.annotate("end", (x_obj[ok[-1]], com_actual[ok[-1]]), xytext=(8, -14),
                    textcoords="offset points", fontsize=9)
    ax.plot([], [], "o", ms=7, mfc="white", mec="0.3", mew=2, ls="none", label="start of run")
    ax.plot([], [], "s", ms=7, color="0.3", ls="none", label="end of run")

    if bounds is not None:
        ax.axhline(bounds[1], label=boundary_label(bounds), **BOUNDARY)
        ax.axhline(bounds[0], **BOUNDARY)
        # the boundary with some room, widened if the run (or a curve) went past it
        seen = np.concatenate([com_actual, com_desired, *[line.get_ydata() for line in ax.lines]])
        seen = np.asarray(seen, dtype=float)
        seen = seen[np.isfinite(seen)]
        room = 0.2 * max(abs(bounds[0]), abs(bounds[1]))
        lo = min(bounds[0] - room, float(seen.min()) - 0.02) if seen.size else bounds[0] - room
        hi = max(bounds[1] + room, float(seen.max()) + 0.02) if seen.size else bounds[1] + room
        ax.set_ylim(lo, hi)
    ax.axhline(0.0, color="0.6", lw=0.6, zorder=0)
    if n == 0:
        no_data(ax)
    ax.set_xlim(x_lo, x_hi)
    ax.set_xlabel(r"object position $x_{obj}$ (palm midpoint) [m]")
    ax.set_ylabel(r"robot CoM $x^{(r)}_{com}$ [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8.5, framealpha=0.9)
    fig.suptitle(
        f"Paper Fig. 8: CoM planner during picking up the object{title_note}\n{_run_title(config)}",
        fontsize=11,
    )
    return fig


def write_run_figures(
    out_dir: Path, log: dict[str, np.ndarray], config: Scenario, summary: Mapping[str, Any]
) -> list[Path]:
    """Write ``fig7_palms.png``, ``fig7_zmp_com.png`` and ``fig8_com_vs_xobj.png`` into ``out_dir``.

    Args:
        out_dir: An existing folder (the run folder).
        log: The run log, channel name → array with ticks on the first axis (see
            :data:`heavylift.io.runlog.CHANNELS`), plus ``phases`` (the phase names) and,
            optionally, ``zmp_com`` (eq. 5). Missing or all-NaN channels are tolerated.
        config: The scenario (as from :func:`heavylift.scenario.load.load_scenario`).
        summary: The run's summary numbers; shown in a text box if present, none required.

    Returns:
        The paths written, in the order above; a scenario with a circle segment also gets
        ``fig4_circle_tracking.png`` and ``fig5_consumed_torque.png``
        (:mod:`heavylift.reports.circle_plots`).
    """
    out_dir = Path(out_dir)
    written = [
        save_atomically(fig7_palms(log, config), out_dir / "fig7_palms.png"),
        save_atomically(fig7_zmp_com(log, config, summary), out_dir / "fig7_zmp_com.png"),
        save_atomically(fig8_com_vs_xobj(log, config), out_dir / "fig8_com_vs_xobj.png"),
    ]
    from heavylift.reports.circle_plots import has_circle, write_circle_figures

    if has_circle(config):  # circle runs also get the paper's Figs. 4 and 5
        written += write_circle_figures(out_dir, log, config, summary)
    from heavylift.reports.experiment_plots import is_friction_study, write_experiment_figures

    if is_friction_study(config):  # the Table 2 experiment and its variants also get Figs. 10 and 11
        written += write_experiment_figures(out_dir, log, config, summary)
    return written
