"""The robot CoM's task of eq. 8 (:class:`ComTask`), whose reference is eqs. 1-7's chain."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class ComTask:
    """The robot CoM's spring-damper of eq. 8: error x_d − x_com (eqs. 6-7), rate the CoM velocity.

    Attributes:
        stiffness: K_cp [N/m] for CoM x, y, z.
        damping: K_cd [N·s/m] for CoM x, y, z.
    """

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    size: ClassVar[int] = 3
    units: ClassVar[tuple[str, ...]] = ("m",) * 3
    name: ClassVar[str] = "com"

    def error(self, robot: Any, desired: NDArray[np.float64]) -> NDArray[np.float64]:
        """e = x_d − x_com [m] for the reference ``desired`` (eqs. 6-7) on ``robot`` at this tick's q."""
        return np.asarray(desired, dtype=float) - robot.com

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        """J_com (3 × n) at this tick's q."""
        return robot.com_jacobian
