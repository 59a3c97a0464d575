"""What every run figure shares: the style (colours, line styles, size), a log channel as a float
array, the phase bands and the planned time axis, and the planner rebuilt from the config for the
eq. 1-4 reference curves."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.transforms import blended_transform_factory
from numpy.typing import NDArray

from heavylift.core.model import nominal_robot_mass
from heavylift.scenario.schema import Scenario

FIGSIZE = (9.0, 7.0)


DPI = 100


# Colours and line styles, shared by the three figures.
DESIRED_LS = "--"


ACTUAL_LS = "-"


PALM_COLOURS = ("tab:blue", "tab:red")  # left, right


PALM_NAMES = ("left", "right")


COM_ACTUAL = "black"


COM_DESIRED = "tab:orange"


COM_REFERENCE = "tab:purple"


ZMP_FT = "tab:red"


ZMP_CONTACT = "tab:green"


MASS_COLOUR = "tab:brown"


TILT_COLOUR = "tab:cyan"


BOUNDARY: dict[str, Any] = dict(color="0.25", ls="--", lw=1.0)


PHASE_LINE: dict[str, Any] = dict(color="0.75", lw=0.8, zorder=0)


STOP_LINE: dict[str, Any] = dict(color="tab:red", ls=":", lw=1.5)


MINUS = "\N{MINUS SIGN}"


def channel(log: dict[str, NDArray[Any]], name: str, n: int, *index: int) -> NDArray[np.float64]:
    """``log[name][:, *index]`` as float, cut or NaN-padded to ``n`` ticks; all NaN if absent."""
    arr = log.get(name)
    if arr is None:
        return np.full(n, np.nan)
    arr = np.asarray(arr, dtype=float)
    if arr.ndim == 0:
        return np.full(n, np.nan)
    # a per-tick channel with trailing axes: pick the component (if the array has that axis)
    if index and arr.ndim > 1:
        try:
            arr = arr[(slice(None),) + index[: arr.ndim - 1]]
        except IndexError:
            return np.full(n, np.nan)
    elif arr.ndim > 1:
        arr = arr.reshape(len(arr), -1)[:, 0]
    if arr.ndim != 1:
        arr = arr.reshape(len(arr), -1)[:, 0]
    if len(arr) >= n:
        return arr[:n]
    return np.concatenate([arr, np.full(n - len(arr), np.nan)])


def has_data(y: NDArray[np.float64]) -> bool:
    return bool(np.isfinite(y).any())


def plot_line(ax: Axes, t: NDArray[np.float64], y: NDArray[np.float64], label: str, **style: Any) -> None:
    """Plot ``y`` against ``t``; an all-NaN channel gets only a legend entry saying so."""
    if has_data(y):
        ax.plot(t, y, label=label, **style)
    else:
        ax.plot([], [], label=f"{label} (not available)", **{**style, "alpha": 0.4})


def phase_segments(log: dict[str, NDArray[Any]], t: NDArray[np.float64]) -> list[tuple[str, float, float]]:
    """Consecutive runs of one phase: (name, start time, end time)."""
    if len(t) == 0 or "phase" not in log:
        return []
    phase = np.asarray(log["phase"]).astype(int)[: len(t)]
    names = [str(p) for p in np.atleast_1d(log.get("phases", np.array([])))]
    starts = np.flatnonzero(np.r_[True, phase[1:] != phase[:-1]])
    ends = np.r_[starts[1:], len(phase)]
    segments = []
    for s, e in zip(starts, ends):
        idx = int(phase[s])
        name = names[idx] if 0 <= idx < len(names) else f"phase {idx}"
        t_end = float(t[e]) if e < len(t) else float(t[-1])
        segments.append((name, float(t[s]), t_end))
    return segments


def planned_duration(config: Scenario) -> float:
    """The plan's length [s], as the task sequencer chains it (:func:`heavylift.analysis.metrics.plan_duration`)."""
    from heavylift.analysis.metrics import plan_duration

    return plan_duration(config)


def time_axis(t: NDArray[np.float64], config: Scenario) -> tuple[float, float, float | None]:
    """x-limits for the time plots and, if the run ended before its plan, the stop time."""
    if len(t) == 0:
        planned = planned_duration(config)
        return 0.0, planned if math.isfinite(planned) else 1.0, None
    t0, t1 = float(t[0]), float(t[-1])
    planned = planned_duration(config)
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    if math.isfinite(planned) and t1 < t0 + planned - max(2.0 * dt, 1e-6):
        return t0, t0 + planned, t1
    return t0, max(t1, t0 + 1e-3), None


def decorate_time_axes(
    axes: list[Axes],
    segments: list[tuple[str, float, float]],
    limits: tuple[float, float, float | None],
) -> None:
    """Phase boundaries on every axis, phase names over the top one, the stop marker."""
    t_lo, t_hi, t_stop = limits
    for ax in axes:
        for _, start, _ in segments[1:]:
            ax.axvline(start, **PHASE_LINE)
        if t_stop is not None:
            ax.axvline(t_stop, **STOP_LINE)
            ax.axvspan(t_stop, t_hi, color="0.93", zorder=0)
        ax.set_xlim(t_lo, t_hi)
        ax.grid(alpha=0.3)
    top = axes[0]
    trans = blended_transform_factory(top.transData, top.transAxes)
    span = max(t_hi - t_lo, 1e-9)
    # Stagger a label upwards when the previous one would not have ended before it starts.
    last_end, level = -math.inf, 0
    for name, start, _end in segments:
        width = len(name) * 0.0085 * span  # rough text width at 7.5 pt on a ~7.5 in wide axis
        x = max(start, t_lo)
        level = level + 1 if x < last_end and level < 1 else 0
        top.text(
            x + 0.004 * span, 1.02 + 0.09 * level, name, transform=trans, fontsize=7.5,
            ha="left", va="bottom", color="0.3", clip_on=False,
        )
        last_end = x + width if level == 0 else max(last_end, x + width)
    if t_stop is not None:
        top.text(
            t_stop + 0.01 * span, 0.5, f"run stopped at {t_stop:.2f} s\n(planned {t_hi - t_lo:.3g} s)",
            transform=trans, fontsize=8.5, color="tab:red", ha="left", va="center", clip_on=True,
        )


def no_data(ax: Axes, text: str = "no data in the log") -> None:
    ax.text(0.5, 0.5, text, transform=ax.transAxes, ha="center", va="center", color="0.5")


def robot_mass(config: Scenario) -> float:
    """m_rob [kg] of the run's robot (its model's nominal mass), for the eq. 4 reference curves."""
    return nominal_robot_mass(config.robot.model, config.robot.spec)
