"""Using the load estimate (issue 19): the palms' shares of the weight by the lever rule.

The paper feeds ε·g_obj forward half and half through the palms (eq. 8) and puts the object's weight
at the palms' midpoint (eq. 4). With the load's CoM estimated (:mod:`heavylift.core.estimation.load`),
each palm carries what statics gives a beam resting on two supports: the left palm's share is

    λ = ((c − p_R)·(p_L − p_R)) / |p_L − p_R|²,  clipped to [0, 1],

c the load CoM and p_L, p_R the palm centres, all in the floor plane (x, y) [m]; λ = ½ at the
midpoint. The part of the CoM off the palm-to-palm line is a moment about that line, which the palms'
orientation springs carry, not a share.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["LoadUse", "lever_shares", "lever_share"]


@dataclass(frozen=True)
class LoadUse:
    """Which uses of the load estimate the controller makes (each a scenario switch, so runs compare).

    Attributes:
        load_com: eq. 4 (x) with the estimated load CoM instead of the palms' midpoint
            (``estimator.load_com``).
        momentum: the controller's mass m̃_obj from the momentum-corrected load estimator instead of
            the paper's F_z formula (``estimator.momentum``); a mass the safety layer froze wins.
        y_compensation: eq. 4 in y with the estimated load CoM y: a CoM y reference that puts the
            total CoM over the support centre, smoothed as eq. 6 (``planner.y_compensation``; off:
            y_d = 0, the robot's own CoM over the centre; the palms' midpoint would give the same).
        lever_split: eq. 8's ε·g_obj split by the lever rule (``controller.lever_split``; off: half each).
    """

    load_com: bool = False
    momentum: bool = False
    y_compensation: bool = False
    lever_split: bool = False


def lever_shares(com: ArrayLike, left: ArrayLike, right: ArrayLike) -> NDArray[np.float64]:
    """The left palm's share λ of the load weight, per row: (n, 2) points in, (n,) out [-].

    Palms at one point (|p_L − p_R| = 0) share half and half.
    """
    c = np.asarray(com, dtype=float)
    pl = np.asarray(left, dtype=float)
    pr = np.asarray(right, dtype=float)
    span = pl - pr
    length2 = np.sum(span * span, axis=-1)
    along = np.sum((c - pr) * span, axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(length2 > 1e-12, along / np.where(length2 > 1e-12, length2, 1.0), 0.5)
    share = np.where(np.isfinite(share), share, 0.5)
    return np.clip(share, 0.0, 1.0)


def lever_share(com: Any, left: Any, right: Any) -> float:
    """:func:`lever_shares` for one tick, with plain floats (the control loop's per-tick cost)."""
    sx, sy = left[0] - right[0], left[1] - right[1]
    length2 = sx * sx + sy * sy
    if not length2 > 1e-12 or not (math.isfinite(com[0]) and math.isfinite(com[1])):
        return 0.5
    share = ((com[0] - right[0]) * sx + (com[1] - right[1]) * sy) / length2
    return 0.0 if share < 0.0 else 1.0 if share > 1.0 else float(share)
