"""The figures of issue 19: where the load's weight sits, the balance in x and y, the palms' shares.

:func:`write_load_figures` adds three PNGs to a run folder whose log has the load estimator's
channels (``load_mass_estimate``, ``load_com_estimate``, ``palm_force_z``):

``load_estimate.png``
    Estimated load mass, CoM x and CoM y against time, over the truth (the scenario's mass; the
    box pose carrying ``object.com_offset``) and the palms' midpoint (the paper's assumption).
``zmp_top_view.png``
    The F/T ZMP in the floor plane (x, y) over the support disk, and the floor contacts' centre of
    pressure (ground truth), a top view.
``palm_forces.png``
    The vertical force each palm is commanded to carry (eq. 8's springs and feed-forward), left and
    right, with the true load weight's lever-rule shares.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure
from numpy.typing import NDArray

from heavylift.reports.figures import save_atomically
from heavylift.scenario.schema import Scenario

__all__ = ["has_load_channels", "write_load_figures"]

G = 9.81
LOAD_CHANNELS = ("load_mass_estimate", "load_com_estimate", "palm_force_z")


def has_load_channels(log: dict[str, NDArray[Any]]) -> bool:
    """Whether the log holds the load estimator's channels (with data)."""
    return all(name in log for name in LOAD_CHANNELS) and bool(np.isfinite(log["load_mass_estimate"]).any())


def _truth(log: dict[str, NDArray[Any]], config: Scenario) -> NDArray[np.float64]:
    from heavylift.analysis.load_eval import true_load_com

    return true_load_com(log, config)


def _load_estimate(log: dict[str, NDArray[Any]], config: Scenario) -> Figure:
    t = log["t"].astype(float)
    fig = Figure(figsize=(9.0, 7.0), dpi=100, layout="constrained")
    axes = fig.subplots(3, 1, sharex=True)
    truth = _truth(log, config)
    held = log["load_mass_estimate"].astype(float) >= 1.0
    axes[0].plot(t, log["load_mass_estimate"], color="tab:brown", label="load estimator (momentum-corrected)")
    axes[0].plot(t, log["mass_estimate"], color="0.5", lw=0.8, label="controller's mass (eq. 4, eq. 8)")
    axes[0].axhline(config.object.mass, color="k", ls="--", lw=1.0, label="true mass")
    axes[0].set_ylabel("load mass [kg]")
    mid = log["palm_model"].astype(float).mean(axis=1)
    for k, (ax, axis) in enumerate(zip(axes[1:], "xy")):
        est = np.where(held, log["load_com_estimate"][:, k].astype(float), np.nan)
        ax.plot(t, truth[:, k], color="k", ls="--", lw=1.0, label="true load CoM")
        ax.plot(t, est, color="tab:brown", label="estimated load CoM")
        ax.plot(t, mid[:, k], color="tab:blue", lw=0.8, alpha=0.7, label="palms' midpoint (paper)")
        ax.set_ylabel(f"load CoM {axis} [m]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle(f"Load mass and centre of mass, estimated against the truth — {config.name}", fontsize=11)
    return fig


def _zmp_top_view(log: dict[str, NDArray[Any]], config: Scenario) -> Figure:
    from heavylift.analysis.metrics import lowpass

    radius = config.plate.radius
    fig = Figure(figsize=(7.0, 7.0), dpi=100, layout="constrained")
    ax = fig.subplots()
    from heavylift.sim.factories import support_of

    polygon = support_of(config).polygon
    if polygon is not None:  # on feet: the soles' convex hull
        closed = np.vstack([polygon, polygon[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="0.25", lw=1.2, label="support polygon (soles' hull)")
        radius = 1.2 * float(np.abs(polygon).max())
    else:
        angle = np.linspace(0, 2 * np.pi, 361)
        ax.plot(radius * np.cos(angle), radius * np.sin(angle), color="0.25", lw=1.2,
                label=f"plate rim (r {radius} m)")
    dt = config.simulation.timestep
    tau = config.safety.balance.zmp_filter_s
    zmp = log["zmp_ft"].astype(float)
    ok = np.isfinite(zmp).all(axis=1)
    if ok.any():
        smooth = np.stack([lowpass(zmp[ok, i], dt, tau) for i in range(2)], axis=1)
        points = ax.scatter(smooth[::20, 0], smooth[::20, 1], c=log["t"][ok][::20], s=3, cmap="viridis",
                            label="F/T ZMP (low-passed as the balance guard)")
        fig.colorbar(points, ax=ax, label="time [s]", shrink=0.7)
    contact = log["zmp_contact"].astype(float)
    cok = np.isfinite(contact).all(axis=1)
    if cok.any():
        ax.plot(contact[cok, 0], contact[cok, 1], color="tab:green", lw=0.6, alpha=0.6, label="floor contacts' CoP")
    ax.set_aspect("equal")
    ax.set_xlim(-1.1 * radius, 1.1 * radius)
    ax.set_ylim(-1.1 * radius, 1.1 * radius)
    ax.set_xlabel("x [m] (forward)")
    ax.set_ylabel("y [m] (left)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="lower left")
    ax.set_title(f"ZMP over the support region, top view — {config.name}", fontsize=11)
    return fig


def _palm_forces(log: dict[str, NDArray[Any]], config: Scenario) -> Figure:
    from heavylift.core.estimation.load_use import lever_shares

    t = log["t"].astype(float)
    fig = Figure(figsize=(9.0, 4.5), dpi=100, layout="constrained")
    ax = fig.subplots()
    force = log["palm_force_z"].astype(float)
    ax.plot(t, force[:, 0], color="tab:blue", label="left palm, commanded (eq. 8)")
    ax.plot(t, force[:, 1], color="tab:red", label="right palm, commanded (eq. 8)")
    truth = _truth(log, config)
    palms = log["palm_model"].astype(float)
    left = lever_shares(truth[:, :2], palms[:, 0, :2], palms[:, 1, :2])
    weight = config.object.mass * G
    after = log["t"] >= 0.0
    if "object_pos" in log:
        risen = log["object_pos"][:, 2] > log["object_pos"][0, 2] + 0.01
        after = risen
    ax.plot(t, np.where(after, left * weight, np.nan), color="tab:blue", ls="--", lw=1.0,
            label="left share of the true weight (lever rule), once lifted")
    ax.plot(t, np.where(after, (1 - left) * weight, np.nan), color="tab:red", ls="--", lw=1.0,
            label="right share of the true weight (lever rule), once lifted")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("vertical palm force [N]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper left")
    ax.set_title(f"Vertical palm forces, left and right — {config.name}", fontsize=11)
    return fig


def write_load_figures(out_dir: Path, log: dict[str, NDArray[Any]], config: Scenario) -> list[Path]:
    """Write ``load_estimate.png``, ``zmp_top_view.png`` and ``palm_forces.png`` into ``out_dir``
    (nothing for a log without the load channels or a scenario without an object)."""
    if not has_load_channels(log) or not config.object.present:
        return []
    out_dir = Path(out_dir)
    return [
        save_atomically(_load_estimate(log, config), out_dir / "load_estimate.png"),
        save_atomically(_zmp_top_view(log, config), out_dir / "zmp_top_view.png"),
        save_atomically(_palm_forces(log, config), out_dir / "palm_forces.png"),
    ]
