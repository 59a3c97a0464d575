"""A toy add-on sensor screen for docs/extending.md: the base F/T sensor carries more than the robot
and ``LIMIT_KG`` — a box heavier than the robot was rated for is in the palms.

Registered by one line, ``SCREENS["overload"] = OverloadScreen``
(:data:`heavylift.core.safety.screen_registry.SCREENS`); a scenario runs it with
``safety.screens: [overload]``.
"""

from __future__ import annotations

from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

GRAVITY = 9.81  # [m/s²]
#: the load the toy robot is rated for [kg]
LIMIT_KG = 5.0


class OverloadScreen:
    """A fault when F_z exceeds (m_rob + LIMIT_KG)·g [N] once the F/T bias is tared."""

    kind: ClassVar[str] = "overload"
    description: ClassVar[str] = f"the F/T sensor carries more than the robot and {LIMIT_KG:g} kg"

    def __init__(self, controller: Any, dt: float) -> None:
        self.estimator = controller.estimator  # its bias [N], once tared
        self.limit_n = (controller.estimator.robot_mass + LIMIT_KG) * GRAVITY

    def check(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
              wrench: NDArray[np.float64]) -> tuple[str, str] | None:
        """``("ft", cause)`` on the first tick past the limit."""
        fz = float(wrench[2]) - self.estimator.bias
        if fz > self.limit_n:
            return "ft", f"F_z {fz:.1f} N > {self.limit_n:.1f} N (the robot and {LIMIT_KG:g} kg)"
        return None
