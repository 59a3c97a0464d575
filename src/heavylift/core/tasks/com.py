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
        weight: the task's weight in a QP's cost (the QP controller sets it from
            ``controller.qp.com_weight``) [-].
        priority: 1, the weighted cost (the only level the controllers solve).
    """

    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    weight: float = 1.0
    priority: int = 1
    size: ClassVar[int] = 3
    units: ClassVar[tuple[str, ...]] = ("m",) * 3
    name: ClassVar[str] = "com"

    def error(self, robot: Any, desired: NDArray[np.float64]) -> NDArray[np.float64]:
        """e = x_d − x_com [m] for the reference ``desired`` (eqs. 6-7) on ``robot`` at this tick's q."""
        return np.asarray(desired, dtype=float) - robot.com

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        """J_com (3 × n) at this tick's q."""
        return robot.com_jacobian

    def write(self, robot: Any, references: Any, error: NDArray[np.float64], rate: NDArray[np.float64]) -> None:
        """This tick's error x_d − x_com into ``error`` [m] and the CoM velocity into ``rate`` [m/s]
        (the CoM damper acts on the CoM velocity itself); nothing without a CoM reference
        (``references.com_desired`` None: no planner, the rows keep a zero error)."""
        desired = references.com_desired
        if desired is None:
            return
        np.subtract(desired, robot.com, out=error)
        rate[:] = robot.com_velocity
