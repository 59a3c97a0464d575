"""Figures that are pure planner arithmetic: the paper's Fig. 2 and the reference curves of Fig. 8.

Drawn with :class:`matplotlib.figure.Figure` and the Agg canvas directly, so no pyplot global
state is touched and no display is needed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from heavylift.core.model import nominal_robot_mass
from heavylift.core.planning.com_planners import BpbPlanner, BpPlanner, ZPlanner, compensated_reference
from heavylift.reports.figures import save_atomically

__all__ = ["write_planner_figures"]


FIG8_OBJECT_MASSES = (0.0, 20.0)
"""The object masses of the paper's Fig. 8 [kg]."""

_X_OBJ = np.linspace(0.0, 1.2, 1201)
"""Object positions the curves are drawn over [m] (1 mm steps, as Fig. 2's axis)."""




def _fig2_planners() -> Figure:
    bpb, bp, zp = BpbPlanner(), BpPlanner(), ZPlanner()
    fig = Figure(figsize=(10.0, 4.2), dpi=120, layout="constrained")
    ax_x, ax_z = fig.subplots(1, 2)

    ax_x.plot(_X_OBJ, bpb.x_target(_X_OBJ), color="tab:red", lw=2, label="BPB-CoM planner (eq. 1)")
    ax_x.plot(_X_OBJ, bp.x_target(_X_OBJ), color="tab:blue", lw=2, label="BP-CoM planner")
    ax_x.axhline(bpb.u_x, color="k", ls="--", lw=1, label=f"support boundary $u_x$ = {bpb.u_x} m")
    ax_x.set_xlim(_X_OBJ[0], _X_OBJ[-1])
    ax_x.set_ylim(-0.02, 0.3)
    ax_x.set_xlabel(r"object position $x_{obj}$ [m]")
    ax_x.set_ylabel(r"total CoM target $x^{(t)}_{com}$ [m]")
    ax_x.set_title("x planners")
    ax_x.grid(alpha=0.3)
    ax_x.legend(loc="lower right")

    ax_z.plot(_X_OBJ, zp.z_target(_X_OBJ), color="tab:green", lw=2, label="z planner (eq. 2)")
    ax_z.axhline(zp.u_z, color="k", ls="--", lw=1, label=f"$u_z$ = {zp.u_z} m")
    ax_z.axhline(zp.l_z, color="k", ls=":", lw=1, label=f"$l_z$ = {zp.l_z} m")
    ax_z.set_xlim(_X_OBJ[0], _X_OBJ[-1])
    ax_z.set_ylim(0.2, 0.8)
    ax_z.set_xlabel(r"object height $z_{obj}$ [m]")
    ax_z.set_ylabel(r"total CoM target $z^{(t)}_{com}$ [m]")
    ax_z.set_title("z planner")
    ax_z.grid(alpha=0.3)
    ax_z.legend(loc="lower right")

    fig.suptitle("Paper Fig. 2: designed BPB-CoM planner and BP-CoM planner")
    return fig


def _fig8_reference() -> Figure:
    bpb = BpbPlanner()
    x_t = bpb.x_target(_X_OBJ)
    fig = Figure(figsize=(7.0, 4.8), dpi=120, layout="constrained")
    ax = fig.subplots()

    for m_obj, color in zip(FIG8_OBJECT_MASSES, ("tab:blue", "tab:red")):
        x_ref = compensated_reference(x_t, _X_OBJ, m_obj, nominal_robot_mass())
        ax.plot(_X_OBJ, x_ref, color=color, lw=2, label=f"CoM planner ($M_{{obj}}$ = {m_obj:g} kg)")
    # The heavy curve's dip is how far back the robot must lean: what Fig. 8 is about.
    heavy = np.asarray(compensated_reference(x_t, _X_OBJ, max(FIG8_OBJECT_MASSES), nominal_robot_mass()))
    lowest = int(np.argmin(heavy))
    x_min, ref_min = float(_X_OBJ[lowest]), float(heavy[lowest])
    ax.plot([x_min], [ref_min], "o", color="tab:red", ms=7)
    ax.annotate(
        f"minimum {ref_min:.3f} m\nat $x_{{obj}}$ = {x_min:.2f} m".replace("-", "\N{MINUS SIGN}"),
        xy=(x_min, ref_min),
        xytext=(x_min + 0.12, ref_min - 0.07),
        arrowprops={"arrowstyle": "->", "color": "0.2"},
    )
    ax.axhline(bpb.u_x, color="k", ls="--", lw=1, label=f"support boundary ±{bpb.u_x} m")
    ax.axhline(-bpb.u_x, color="k", ls="--", lw=1)
    ax.axhline(0.0, color="0.6", lw=0.8)
    ax.set_xlim(_X_OBJ[0], _X_OBJ[-1])
    ax.set_ylim(-0.3, 0.3)
    ax.set_xlabel(r"object position $x_{obj}$ [m]")
    ax.set_ylabel(r"robot CoM reference $x^{(r)}_{com,ref}$ [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left")
    ax.set_title(
        "Paper Fig. 8: BPB-CoM planner, robot CoM reference (eq. 4), "
        f"$m_{{rob}}$ = {nominal_robot_mass():g} kg"
    )
    return fig


def write_planner_figures(out_dir: Path) -> list[Path]:
    """Write ``fig2_planners.png`` and ``fig8_reference.png`` into ``out_dir``.

    The folder is created if needed; each file is written under a temporary name and renamed,
    so an interrupted call leaves no half-written PNG.

    Returns:
        The paths written, in that order.
    """
    from heavylift.io.outputs import check_output_dir, ensure_folder

    out_dir = ensure_folder(check_output_dir(out_dir, "plot"), "plot")
    return [
        save_atomically(_fig2_planners(), out_dir / "fig2_planners.png"),
        save_atomically(_fig8_reference(), out_dir / "fig8_reference.png"),
    ]
