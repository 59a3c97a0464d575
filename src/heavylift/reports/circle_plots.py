"""The figures of a circle run (paper Sec. 4.2), in the style of the paper's Figs. 4 and 5.

:func:`write_circle_figures` adds two PNGs to a run folder whose scenario has a circle segment:

``fig4_circle_tracking.png``
    Fig. 4: palm x and z, robot CoM x and z against time, desired dashed and actual solid, with
    the ranges the paper's Fig. 4 spans (CoM x 0 … 0.2 m, z 0.5 … 0.65 m) as light bands.
``fig5_consumed_torque.png``
    Fig. 5 for one run: consumed torque Σ_i τ_i² against time [10⁴ N²·m²], the ticks with the
    palms near the robot (x < 0.35 m) and on the far side (x > 0.65 m) shaded, their means drawn.

The full-speed turns (after the smooth start, before the smooth stop) are the white part of the
time axis; the approach and the ramps are shaded grey, as they are left out of the summary's
circle metrics. Drawn with :class:`matplotlib.figure.Figure` on the Agg canvas (no pyplot), each
PNG written under a temporary name and renamed.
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

from heavylift.analysis.metrics import FAR_X_M, NEAR_X_M, circle_windows
from heavylift.analysis.torque import consumed_torque_per_tick
from heavylift.reports.figures import save_atomically
from heavylift.scenario.schema import Scenario

__all__ = ["has_circle", "tau2", "turns_mask", "write_circle_figures", "TAU2_UNIT"]

TAU2_UNIT = 1.0e4
"""Fig. 5's axis unit [N²·m²]."""

PAPER_COM_X = (0.0, 0.2)
PAPER_COM_Z = (0.5, 0.65)
"""CoM ranges of the paper's Fig. 4 [m]."""

DESIRED, ACTUAL = "--", "-"
PALM_COLOUR = "tab:blue"
COM_DESIRED = "tab:orange"
COM_ACTUAL = "black"
TAU2_COLOUR = "tab:red"
NEAR_COLOUR = "tab:green"
FAR_COLOUR = "tab:purple"
OUTSIDE: dict[str, Any] = dict(color="0.92", zorder=0, lw=0)
PAPER_RANGE: dict[str, Any] = dict(color="tab:olive", ls=":", lw=1.6)


def has_circle(config: Scenario) -> bool:
    """Whether the scenario has a circle segment."""
    return any(task.circle is not None for task in config.tasks)


def tau2(log: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Consumed torque of every tick, Σ_i τ_i² over the commanded torques [N²·m²]."""
    return consumed_torque_per_tick(log["tau"])


def turns_mask(log: dict[str, NDArray[Any]], config: Scenario) -> NDArray[np.bool_]:
    """Ticks inside the full-speed turns of the circle segments."""
    t = np.asarray(log["t"], dtype=float)
    inside = np.zeros(len(t), dtype=bool)
    for begin, end in circle_windows(config):
        inside |= (t >= begin) & (t <= end)
    return inside


def palm_mid_x(log: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """x of the actual palms' midpoint [m] (the summary's near/far criterion)."""
    return np.asarray(log["palm"], dtype=float)[:, :, 0].mean(axis=1)


def shade_outside_turns(ax: Axes, t: NDArray[np.float64], config: Scenario) -> None:
    """Grey over the time outside the full-speed turns (approach, smooth start and stop)."""
    if len(t) == 0:
        return
    edges = [float(t[0])]
    for begin, end in circle_windows(config):
        edges += [begin, end]
    edges.append(float(t[-1]))
    for lo, hi in zip(edges[0::2], edges[1::2]):
        if hi > lo:
            ax.axvspan(lo, hi, **OUTSIDE)


def shade_mask(ax: Axes, t: NDArray[np.float64], mask: NDArray[np.bool_], **style: Any) -> None:
    """Vertical bands over the runs of ``mask`` (the first one labelled)."""
    if not mask.any():
        return
    edges = np.flatnonzero(np.diff(np.r_[0, mask.astype(np.int8), 0]))
    label = style.pop("label", None)
    for k, (a, b) in enumerate(zip(edges[0::2], edges[1::2])):
        ax.axvspan(t[a], t[b - 1], label=label if k == 0 else None, **style)




def run_title(config: Scenario) -> str:
    return f"scenario '{config.name}', planner {config.planner.kind}"


def _fig4(log: dict[str, NDArray[Any]], config: Scenario, summary: Mapping[str, Any]) -> Figure:
    t = np.asarray(log["t"], dtype=float)
    palm_d = np.asarray(log["palm_target"], dtype=float)[:, 0]
    palm_a = np.asarray(log["palm"], dtype=float)[:, 0]
    com_d = np.asarray(log["com_desired"], dtype=float)
    com_a = np.asarray(log["com"], dtype=float)
    fig = Figure(figsize=(11.0, 6.5), dpi=100, layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    panels = (
        (axes[0, 0], palm_d[:, 0], palm_a[:, 0], "(a) left palm x [m]", PALM_COLOUR, PALM_COLOUR, None),
        (axes[1, 0], palm_d[:, 2], palm_a[:, 2], "(b) left palm z [m]", PALM_COLOUR, PALM_COLOUR, None),
        (axes[0, 1], com_d[:, 0], com_a[:, 0], "(c) robot CoM x [m]", COM_DESIRED, COM_ACTUAL, PAPER_COM_X),
        (axes[1, 1], com_d[:, 2], com_a[:, 2], "(d) robot CoM z [m]", COM_DESIRED, COM_ACTUAL, PAPER_COM_Z),
    )
    for ax, desired, actual, label, c_d, c_a, band in panels:
        shade_outside_turns(ax, t, config)
        if band is not None:
            ax.axhline(band[0], label=f"paper Fig. 4 range {band[0]:g} … {band[1]:g} m", **PAPER_RANGE)
            ax.axhline(band[1], **PAPER_RANGE)
        if np.isfinite(desired).any():
            ax.plot(t, desired, color=c_d, ls=DESIRED, lw=1.6, label="desired")
        else:
            ax.plot([], [], color=c_d, ls=DESIRED, label="desired (no CoM task)")
        ax.plot(t, actual, color=c_a, ls=ACTUAL, lw=1.0, label="actual")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="best", fontsize=8, framealpha=0.85)
        if len(t):
            ax.set_xlim(t[0], t[-1])
    for ax in axes[1]:
        ax.set_xlabel("time [s]")
    numbers = []
    for key, text in (("track_err_rms_m", "palm error RMS {:.1f} mm"), ("com_err_rms_m", "CoM error RMS {:.1f} mm")):
        value = summary.get(key)
        if isinstance(value, float) and math.isfinite(value):
            numbers.append(text.format(1000 * value))
    for axis, lo, hi in (("x", "circle_com_x_min_m", "circle_com_x_max_m"),
                         ("z", "circle_com_z_min_m", "circle_com_z_max_m")):
        a, b = summary.get(lo), summary.get(hi)
        if isinstance(a, float) and isinstance(b, float) and math.isfinite(a) and math.isfinite(b):
            numbers.append(f"CoM {axis} {a:.3f} … {b:.3f} m")
    note = ("\nover the turns: " + ", ".join(numbers)) if numbers else ""
    fig.suptitle(
        "Paper Fig. 4: circle tracking, desired (dashed) vs actual (solid); grey: approach and smooth "
        f"start/stop\n{run_title(config)}{note}", fontsize=10.5)
    return fig


def _fig5(log: dict[str, NDArray[Any]], config: Scenario, summary: Mapping[str, Any]) -> Figure:
    t = np.asarray(log["t"], dtype=float)
    value = tau2(log) / TAU2_UNIT
    inside = turns_mask(log, config)
    x_mid = palm_mid_x(log)
    fig = Figure(figsize=(10.0, 4.8), dpi=100, layout="constrained")
    ax = fig.subplots()
    shade_outside_turns(ax, t, config)
    shade_mask(ax, t, inside & (x_mid < NEAR_X_M), color=NEAR_COLOUR, alpha=0.12, lw=0, zorder=0,
               label=f"palms near the robot (x < {NEAR_X_M:g} m)")
    shade_mask(ax, t, inside & (x_mid > FAR_X_M), color=FAR_COLOUR, alpha=0.12, lw=0, zorder=0,
               label=f"palms on the far side (x > {FAR_X_M:g} m)")
    ax.plot(t, value, color=TAU2_COLOUR, lw=1.0, label=r"$\Sigma\tau_i^2$")
    for key, colour, name in (("tau2_near_Nm2", NEAR_COLOUR, "near"), ("tau2_far_Nm2", FAR_COLOUR, "far"),
                              ("tau2_mean_Nm2", "0.3", "all turns")):
        mean = summary.get(key)
        if isinstance(mean, float) and math.isfinite(mean):
            ax.axhline(mean / TAU2_UNIT, color=colour, ls=":", lw=1.5,
                       label=f"mean {name}: {mean / TAU2_UNIT:.3f}·10⁴ N²m²")
    if len(t):
        ax.set_xlim(t[0], t[-1])
    ax.set_ylim(bottom=0.0)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"consumed torque $\Sigma\tau_i^2$ [10⁴ N²·m²]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", fontsize=8, framealpha=0.9)
    fig.suptitle(f"Paper Fig. 5 (one planner): consumed torque against time\n{run_title(config)}", fontsize=11)
    return fig


def write_circle_figures(out_dir: Path, log: dict[str, NDArray[Any]], config: Scenario,
                         summary: Mapping[str, Any]) -> list[Path]:
    """Write ``fig4_circle_tracking.png`` and ``fig5_consumed_torque.png`` into ``out_dir``.

    Args:
        out_dir: An existing folder (the run folder).
        log: The run log (channels ``t``, ``tau``, ``palm``, ``palm_target``, ``com``,
            ``com_desired`` of :data:`heavylift.io.runlog.CHANNELS`).
        config: The resolved scenario; it must have a circle segment.
        summary: The run's summary (its circle metrics are drawn if present).
    """
    out_dir = Path(out_dir)
    return [
        save_atomically(_fig4(log, config, summary), out_dir / "fig4_circle_tracking.png"),
        save_atomically(_fig5(log, config, summary), out_dir / "fig5_consumed_torque.png"),
    ]
