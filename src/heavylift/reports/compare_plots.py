"""Figures that put several runs of one scenario side by side (``heavylift compare``).

:func:`write_compare_figures` writes, for any scenario:

``compare_overlay.png``
    Every run against time, one colour per planner: (a) F/T ZMP x, (b) robot CoM x (actual
    solid, desired dashed), (c) plate tilt, (d) consumed torque Σ_i τ_i².

and, when the scenario has a circle segment (paper Sec. 4.2):

``compare_fig5_consumed_torque.png``
    The paper's Fig. 5: Σ_i τ_i² against time for every planner on one plot [10⁴ N²·m²], the
    near (x < 0.35 m) and far (x > 0.65 m) parts of the turns shaded, with the paper's numbers
    beside ours.
``compare_tau2_by_joint.png``
    Where the difference comes from: mean τ_j² of each joint (left and right arm summed) while
    the palms are near and far, one bar per planner.
"""

from __future__ import annotations

from collections.abc import Mapping

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from heavylift.analysis.metrics import near_far_x
from heavylift.core.model import layout_for
from heavylift.robots import RobotSpec
from heavylift.reports.run_plots import boundary_label, support_x_bounds
from heavylift.reports.circle_plots import (
    FAR_COLOUR,
    NEAR_COLOUR,
    TAU2_UNIT,
    has_circle,
    palm_mid_x,
    save_atomically,
    shade_mask,
    shade_outside_turns,
    tau2,
    turns_mask,
)
from heavylift.scenario.schema import Scenario

__all__ = ["ComparedRun", "write_compare_figures", "joint_groups"]

PLANNER_COLOURS = {"bpb": "tab:red", "bp": "tab:blue", "fixed": "tab:green", "none": "tab:gray"}
EXTRA_COLOURS = ("tab:orange", "tab:purple", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")

PAPER_FIG5 = ("paper Fig. 5 [10⁴ N²m²]:\nnear the origin: BP min ≈ 0.47,\nBPB ≈ 0.18 (≈ 40 % less);\n"
              "far side: both peak alike;\noverall ≈ 0.2 … 2.2")


@dataclass(frozen=True)
class ComparedRun:
    """One run of the comparison: its planner, log arrays, resolved config and summary."""

    planner: str
    log: dict[str, NDArray[Any]]
    config: Scenario
    summary: Mapping[str, Any]


def _colour(planner: str, k: int) -> str:
    return PLANNER_COLOURS.get(planner, EXTRA_COLOURS[k % len(EXTRA_COLOURS)])


def joint_groups(robot: RobotSpec) -> list[tuple[str, list[int]]]:
    """Joint types with the indices they cover in the paper's order (the two arms' i-th joints
    together, labelled by the left one's name without its side), then the trunk joints; of
    ``robot``."""
    left, right = robot.arms["left"], robot.arms["right"]
    out = [(name.replace("left_", "").replace("_left", ""), [i, len(left) + i])
           for i, name in enumerate(left) if i < len(right)]
    start = len(left) + len(right)
    return out + [(name, [start + k]) for k, name in enumerate(robot.trunk)]


def _series(log: dict[str, NDArray[Any]], name: str, *index: int) -> NDArray[np.float64]:
    arr = log.get(name)
    n = len(log["t"])
    if arr is None:
        return np.full(n, np.nan)
    arr = np.asarray(arr, dtype=float)
    return arr[(slice(None),) + index] if index else arr


def _overlay(runs: list[ComparedRun]) -> Figure:
    fig = Figure(figsize=(10.0, 8.5), dpi=100, layout="constrained")
    axes = fig.subplots(4, 1, sharex=True)
    ax_zmp, ax_com, ax_tilt, ax_tau = axes
    config = runs[0].config
    bounds = support_x_bounds(config)
    circle = has_circle(config)
    for k, run in enumerate(runs):
        t = np.asarray(run.log["t"], dtype=float)
        c = _colour(run.planner, k)
        ax_zmp.plot(t, _series(run.log, "zmp_ft", 0), color=c, lw=1.0, label=run.planner)
        ax_com.plot(t, _series(run.log, "com", 0), color=c, lw=1.1, label=f"{run.planner} actual")
        desired = _series(run.log, "com_desired", 0)
        if np.isfinite(desired).any():
            ax_com.plot(t, desired, color=c, lw=1.3, ls="--", alpha=0.8, label=f"{run.planner} desired")
        ax_tilt.plot(t, _series(run.log, "plate_tilt"), color=c, lw=1.0, label=run.planner)
        ax_tau.plot(t, tau2(run.log) / TAU2_UNIT, color=c, lw=0.9, label=run.planner)
    if bounds is not None:  # a plate: ±radius; feet: the soles' hull's back and front edge
        lo, hi = bounds
        label = f"support boundary {hi:g} m" if lo == -hi else boundary_label(bounds)
        for ax in (ax_zmp, ax_com):
            ax.axhline(hi, color="0.25", ls="--", lw=1.0, label=label)
            ax.axhline(lo, color="0.25", ls="--", lw=1.0)
    t0 = np.asarray(runs[0].log["t"], dtype=float)
    feet = bounds is not None and bounds[0] != -bounds[1]  # a polygon: the soles' hull, no plate
    for ax, label in zip(axes, ("(a) F/T ZMP x [m]", "(b) robot CoM x [m]",
                                "(c) base tilt [deg]" if feet else "(c) plate tilt [deg]",
                                "(d) $\\Sigma\\tau_i^2$ [10⁴ N²m²]")):
        if circle:
            shade_outside_turns(ax, t0, config)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8, frameon=False)
    if len(t0):
        ax_tau.set_xlim(t0[0], max(float(np.asarray(r.log["t"])[-1]) for r in runs if len(r.log["t"])))
    ax_tau.set_xlabel("time [s]")
    note = "; grey: outside the full-speed turns" if circle else ""
    fig.suptitle(f"scenario '{config.name}': planners compared{note}", fontsize=11)
    return fig


def _fig5(runs: list[ComparedRun]) -> Figure:
    config = runs[0].config
    fig = Figure(figsize=(10.0, 6.4), dpi=100, layout="constrained")
    ax, notes = fig.subplots(2, 1, height_ratios=(4.0, 1.0))
    notes.axis("off")
    t0 = np.asarray(runs[0].log["t"], dtype=float)
    shade_outside_turns(ax, t0, config)
    inside, x_mid = turns_mask(runs[0].log, config), palm_mid_x(runs[0].log)
    near_x, far_x = near_far_x(config)
    shade_mask(ax, t0, inside & (x_mid < near_x), color=NEAR_COLOUR, alpha=0.12, lw=0, zorder=0,
               label=f"palms near ({runs[0].planner} run: x < {near_x:g} m)")
    shade_mask(ax, t0, inside & (x_mid > far_x), color=FAR_COLOUR, alpha=0.12, lw=0, zorder=0,
               label=f"palms far (x > {far_x:g} m)")
    lines = []
    for k, run in enumerate(runs):
        t = np.asarray(run.log["t"], dtype=float)
        ax.plot(t, tau2(run.log) / TAU2_UNIT, color=_colour(run.planner, k), lw=1.1, label=run.planner.upper())
        s = run.summary
        vals: list[Any] = [s.get(key) for key in ("tau2_near_Nm2", "tau2_far_Nm2", "tau2_min_Nm2", "tau2_max_Nm2")]
        if all(isinstance(v, float) and math.isfinite(v) for v in vals):
            near, far, lo, hi = (v / TAU2_UNIT for v in vals)
            lines.append(f"{run.planner.upper():>5}: near mean {near:.3f}, far mean {far:.3f}, "
                         f"min {lo:.3f}, max {hi:.3f}")
    if len(runs) >= 2:
        a, b = runs[0].summary, runs[-1].summary
        for key, name in (("tau2_near_Nm2", "near"), ("tau2_far_Nm2", "far")):
            x, y = a.get(key), b.get(key)
            if isinstance(x, float) and isinstance(y, float) and y > 0:
                lines.append(f"{name} ratio {runs[0].planner}/{runs[-1].planner} = {x / y:.2f}")
    notes.text(0.0, 1.0, "ours [10⁴ N²m²], over the turns:\n" + "\n".join(lines), transform=notes.transAxes,
               ha="left", va="top", fontsize=8, family="monospace")
    ax.text(1.02, 0.62, PAPER_FIG5, transform=ax.transAxes, ha="left", va="top", fontsize=8,
            family="monospace", color="0.3")
    if len(t0):
        ax.set_xlim(t0[0], t0[-1])
    ax.set_ylim(0.0, None)
    ax.set_xlabel("time [s]")
    ax.set_ylabel(r"consumed torque $\Sigma\tau_i^2$ [10⁴ N²·m²]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8.5, frameon=False)
    fig.suptitle(f"Paper Fig. 5: consumed torque of the CoM planners, scenario '{config.name}'",
                 fontsize=11)
    return fig


def _by_joint(runs: list[ComparedRun]) -> Figure:
    robot = layout_for(runs[0].config.robot.spec, runs[0].config.robot.model)
    groups = joint_groups(robot.spec)
    names = robot.joint_names
    fig = Figure(figsize=(11.0, 6.5), dpi=100, layout="constrained")
    axes = fig.subplots(2, 1)
    width = 0.8 / max(len(runs), 1)
    x = np.arange(len(groups))
    near_x, far_x = near_far_x(runs[0].config) if runs else (math.nan, math.nan)
    for ax, key, title in zip(axes, ("tau2_near_by_joint_Nm2", "tau2_far_by_joint_Nm2"),
                              (f"palms near the robot (x < {near_x:g} m)",
                               f"palms on the far side (x > {far_x:g} m)")):
        for k, run in enumerate(runs):
            per_joint = run.summary.get(key) or {}
            heights = [sum(float(per_joint.get(names[j]) or 0.0) for j in idx) for _, idx in groups]
            total = sum(heights)
            bars = ax.bar(x + (k - (len(runs) - 1) / 2) * width, heights, width, color=_colour(run.planner, k),
                          label=f"{run.planner.upper()} (Σ = {total:.0f} N²m²)")
            for bar, h in zip(bars, heights):
                if total > 0 and h > 0.02 * total:
                    ax.annotate(f"{h:.0f}", (bar.get_x() + bar.get_width() / 2, h), xytext=(0, 2),
                                textcoords="offset points", ha="center", fontsize=7)
        ax.set_xticks(x, [name.replace("_", "\n") for name, _ in groups], fontsize=8)
        ax.set_ylabel(r"mean $\tau_j^2$ [N²m²]")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, axis="y")
        ax.legend(loc="upper left", fontsize=8.5)
    fig.suptitle("Consumed torque by joint over the turns (arm joints: left + right)", fontsize=11)
    return fig


def write_compare_figures(out_dir: Path, runs: list[ComparedRun]) -> list[Path]:
    """Write the comparison figures of ``runs`` (same scenario, one per planner) into ``out_dir``.

    Returns the paths written: ``compare_overlay.png`` always, and for a circle scenario also
    ``compare_fig5_consumed_torque.png`` and ``compare_tau2_by_joint.png``.
    """
    out_dir = Path(out_dir)
    written = [save_atomically(_overlay(runs), out_dir / "compare_overlay.png")]
    if runs and has_circle(runs[0].config):
        written.append(save_atomically(_fig5(runs), out_dir / "compare_fig5_consumed_torque.png"))
        written.append(save_atomically(_by_joint(runs), out_dir / "compare_tau2_by_joint.png"))
    return written
