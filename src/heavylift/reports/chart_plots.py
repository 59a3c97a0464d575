"""The load chart's figures: a heat map per planner and plate, and capacity-against-reach curves.

Both mark the paper's Table 1 pick-up (20 kg at x 0.60, z 0.20 m) on the paper's robot; given the
robot's mass m_rob, both also give the payload-to-robot mass ratio (issue 16). Drawn with
:class:`matplotlib.figure.Figure` on the Agg canvas: no pyplot state, no display.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from heavylift.core.control.registry import DEFAULT_CONTROLLER
from heavylift.reports.figures import save_atomically

__all__ = ["LIMIT_MARKS", "ChartTable", "write_chart_figures"]

TABLE1 = (0.60, 0.20, 20.0)
"""Box centre x, z [m] and mass [kg] of the paper's Table 1 pick-up."""

_PLANNER_COLOURS = {"bpb": "tab:red", "bp": "tab:blue", "none": "tab:gray", "fixed": "tab:green"}
LIMIT_MARKS = {"tipped": "T", "rocked": "R", "dropped": "D", "not lifted": "L", "torque": "τ"}
"""The heatmap's letter for what failed at the next mass tried (a chart row's ``limited_by``)."""
_Z_STYLES = ("-", "--", ":", "-.")


def _float(text: str) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


def _series(row: dict[str, str]) -> str:
    """A row's series: its planner, with the controller when it is not eq. 8 (``bpb``, ``bpb+qp``)."""
    controller = row.get("controller") or DEFAULT_CONTROLLER
    return row["planner"] if controller == DEFAULT_CONTROLLER else f"{row['planner']}+{controller}"


def _title(series: str) -> str:
    """``BPB planner`` (eq. 8) or ``BPB planner, QP`` for a series name."""
    planner, _, controller = series.partition("+")
    return f"{planner.upper()} planner" + (f", {controller.upper()}" if controller else "")


class ChartTable:
    """The rows of ``chart.csv`` as arrays: capacity [kg] on a (series, radius, z, x) grid, a series
    a planner and controller (:attr:`planners`: ``bpb`` for eq. 8, ``bpb+qp`` for the QP)."""

    def __init__(self, rows: Sequence[dict[str, str]]) -> None:
        self.planners = list(dict.fromkeys(_series(r) for r in rows))
        self.radii = sorted({_float(r["plate.radius"]) for r in rows})
        self.xs = sorted({_float(r["object.x"]) for r in rows})
        self.zs = sorted({_float(r["object.z"]) for r in rows})
        shape = (len(self.planners), len(self.radii), len(self.zs), len(self.xs))
        self.mass = np.full(shape, np.nan)
        self.limit = np.full(shape, "", dtype=object)
        for r in rows:
            i = (self.planners.index(_series(r)), self.radii.index(_float(r["plate.radius"])),
                 self.zs.index(_float(r["object.z"])), self.xs.index(_float(r["object.x"])))
            self.mass[i] = _float(r["mass_max_kg"])
            self.limit[i] = r.get("limited_by", "")


def _index_of(value: float, centres: Sequence[float]) -> float | None:
    """Where ``value`` [m] falls on a heatmap axis whose cells are the ``centres`` [m], one cell a
    unit wide (linear between neighbouring centres); None outside the charted range."""
    if not centres[0] <= value <= centres[-1]:
        return None
    return float(np.interp(value, centres, np.arange(len(centres))))


def _support_title(radius: float, feet: bool, short: bool = True) -> str:
    if feet:  # no plate: plate.radius is unused
        return "on its own feet"
    return f"plate r = {radius:.2f} m" if short else f"plate radius {radius:.2f} m"


def _heatmap(table: ChartTable, robot_mass: float | None = None, table1: bool = True, feet: bool = False) -> Figure:
    n_rows, n_cols = len(table.radii), len(table.planners)
    panel_width = max(3.9, (1.2 if robot_mass else 0.7) * len(table.xs))  # [in]: room for each label
    fig = Figure(figsize=(max(panel_width * n_cols + 1.2, 8.0), 3.5 * n_rows + 0.6), dpi=120, layout="constrained")
    axes = np.atleast_2d(fig.subplots(n_rows, n_cols, squeeze=False))
    finite = table.mass[np.isfinite(table.mass)]
    norm = Normalize(0.0, max(float(finite.max()) if finite.size else 1.0, TABLE1[2] if table1 else 0.0))
    # one equal cell per charted value, whatever the spacing (the default x grid mixes 5 and 25 cm)
    x_edges, z_edges = np.arange(len(table.xs) + 1) - 0.5, np.arange(len(table.zs) + 1) - 0.5
    star = (_index_of(TABLE1[0], table.xs), _index_of(TABLE1[1], table.zs)) if table1 else (None, None)
    mesh = None
    for j, radius in enumerate(table.radii):
        for i, planner in enumerate(table.planners):
            ax = axes[j, i]
            grid = table.mass[i, j]
            ax.set_facecolor("0.85")
            mesh = ax.pcolormesh(x_edges, z_edges, np.ma.masked_invalid(grid), cmap="viridis", norm=norm,
                                 edgecolors="white", linewidth=1.0)
            for zi in range(len(table.zs)):
                for xi in range(len(table.xs)):
                    mass, limit = grid[zi, xi], table.limit[i, j, zi, xi]
                    if not math.isfinite(mass):
                        if limit:  # charted, but the box would stand on the plate ("" : not charted)
                            ax.text(xi, zi, "n/a", ha="center", va="center", fontsize=8, color="0.3")
                        continue
                    mark = LIMIT_MARKS.get(limit, "≥" if limit.startswith("none") else "")
                    kg = f"{mass:.2f}".rstrip("0").rstrip(".")  # 52, 53.5, 2.25: the bisection's own steps
                    text = f"≥{kg}" if mark == "≥" else f"{kg} {mark}"
                    if robot_mass:
                        text += f"\n{mass / robot_mass:.3f} m_rob"
                    light = norm(mass) > 0.6
                    # keep the number off the Table 1 star when the star falls in its cell: move it away
                    shift = 0.0
                    if star[0] is not None and star[1] is not None and abs(star[0] - xi) < 0.5 \
                            and abs(star[1] - zi) < 0.5:
                        shift = 0.25 if star[1] < zi else -0.25
                    ax.text(xi, zi + shift, text, ha="center", va="center", fontsize=9,
                            color="black" if light else "white")
            if star[0] is not None and star[1] is not None:
                ax.plot(star[0], star[1], marker="*", ms=14, mfc="none", mec="red", mew=1.8, ls="none",
                        label=f"Table 1: {TABLE1[2]:.0f} kg at x {TABLE1[0]:.2f}, z {TABLE1[1]:.2f} m")
            ax.set_title(f"{_title(planner)}, {_support_title(radius, feet)}", fontsize=10)
            ax.set_xticks(range(len(table.xs)), [f"{x:.2f}" for x in table.xs])
            ax.set_yticks(range(len(table.zs)), [f"{z:.2f}" for z in table.zs])
            ax.set_xlabel("box centre x [m]")
            ax.set_ylabel("box centre z [m]")
            ax.set_xlim(x_edges[0], x_edges[-1])
            ax.set_ylim(z_edges[0], z_edges[-1])
    if star[0] is not None and star[1] is not None:
        axes[0, 0].legend(loc="upper right", fontsize=8, framealpha=0.9)
    if mesh is not None:
        fig.colorbar(mesh, ax=axes, label="largest mass lifted [kg]", shrink=0.9)
    ratio = f" and over the robot's {robot_mass:.1f} kg" if robot_mass else ""
    marks = ", ".join(f"{mark} {'at torque limits' if limit == 'torque' else limit}"
                      for limit, mark in LIMIT_MARKS.items())
    fig.suptitle(f"Load chart: the largest box lifted without tipping or dropping it [kg]{ratio}\n"
                 f"what failed at the next mass tried: {marks}; ≥: none failed",
                 fontsize=10)
    return fig


def _curves(table: ChartTable, robot_mass: float | None = None, table1: bool = True, feet: bool = False) -> Figure:
    n = len(table.radii)
    fig = Figure(figsize=(6.4 * n, 4.4), dpi=120, layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, n, squeeze=False)[0])
    for j, radius in enumerate(table.radii):
        ax = axes[j]
        for i, planner in enumerate(table.planners):
            for zi, z in enumerate(table.zs):
                qp = "+" in planner
                ax.plot(table.xs, table.mass[i, j, zi], color=_PLANNER_COLOURS.get(planner.split("+")[0], f"C{i}"),
                        ls=_Z_STYLES[zi % len(_Z_STYLES)], marker="s" if qp else "o", ms=4, alpha=0.7 if qp else 1.0,
                        label=f"{_title(planner).replace(' planner', '')}, z = {z:.2f} m")
        if table1:
            ax.plot(TABLE1[0], TABLE1[2], marker="*", ms=15, color="red", ls="none", label="Table 1 (20 kg, z 0.20)")
        ax.set_title(_support_title(radius, feet, short=False), fontsize=10)
        ax.set_xlabel("box centre x [m]")
        ax.set_ylabel("largest mass lifted [kg]")
        if robot_mass:
            m = float(robot_mass)
            side = ax.secondary_yaxis("right", functions=(lambda kg, m=m: kg / m, lambda r, m=m: r * m))
            side.set_ylabel(f"payload / robot mass ({m:.1f} kg) [-]")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
    fig.suptitle("Load chart: capacity against reach, per planner (+qp: the QP controller) and height", fontsize=10)
    return fig


def write_chart_figures(out_dir: Path, rows: Sequence[dict[str, str]], robot_mass: float | None = None,
                        table1: bool = True, support: str = "plate") -> list[Path]:
    """Write ``load_chart_heatmap.png`` and ``load_chart_curves.png`` into ``out_dir``
    (``robot_mass`` [kg]: add the payload-to-robot mass ratio; ``table1``: mark Table 1's pick-up;
    ``support``: the robot's support kind, ``feet`` titles the panels without a plate)."""
    out_dir = Path(out_dir)
    table = ChartTable(rows)
    feet = support == "feet"
    return [save_atomically(_heatmap(table, robot_mass, table1, feet), out_dir / "load_chart_heatmap.png"),
            save_atomically(_curves(table, robot_mass, table1, feet), out_dir / "load_chart_curves.png")]
