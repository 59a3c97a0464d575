"""A toy CoM planner for docs/extending.md: the total CoM halfway to the object, up to eq. 1's bound.

Registered by one line, ``PLANNER_CLASSES["halfway"] = HalfwayPlanner``
(:data:`heavylift.core.planning.com_planners.PLANNER_CLASSES`); its parameter ``u_x`` is fed by the
scenario's ``planner.u_x``, the field of the same name.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from heavylift.core.planning.com_planners import ArrayOrFloat


@dataclass(frozen=True, slots=True)
class HalfwayPlanner:
    """x_t = min(x_obj / 2, u_x): the total CoM follows the object at half its distance [m]."""

    kind: ClassVar[str] = "halfway"
    #: a target of the total CoM: eq. 4 turns it into the robot's own with the mass estimate
    targets_total_com: ClassVar[bool] = True

    u_x: float = 0.2  #: the support boundary [m]

    def x_target(self, x_obj: ArrayOrFloat) -> ArrayOrFloat:
        """The total CoM's target x [m] for the object at ``x_obj`` [m]."""
        if isinstance(x_obj, (float, int)):
            return min(0.5 * x_obj, self.u_x)
        return np.minimum(0.5 * np.asarray(x_obj, dtype=float), self.u_x)
