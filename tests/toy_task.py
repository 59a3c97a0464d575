"""A toy task for docs/extending.md: the two hold frames kept level, one row, in one file.

    x = z_left − z_right [m] held at 0: e = 0 − x = z_right − z_left, J = ∂x/∂q = J_left,z − J_right,z
    (1 × n), the rate J·q̇ = ẋ (eq. 8's convention: force K·e − D·J·q̇, torque Jᵀ·force)

Registered by one line, ``TASK_CLASSES["level_palms"] = LevelPalmsTask``
(:data:`heavylift.core.tasks.registry.TASK_CLASSES`); a controller takes it in its task list
(``WholeBodyController(..., tasks=[*default_tasks(gains), LevelPalmsTask(...)])``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class LevelPalmsTask:
    """The palms' height difference as a spring-damper: K·(z_r − z_l) − D·ė, in eq. 8's rows."""

    stiffness: tuple[float, ...] = (500.0,)  # [N/m]
    damping: tuple[float, ...] = (20.0,)  # [N·s/m]
    kp: float = 50.0  # a QP's [1/s²]
    kd: float = 10.0  # a QP's [1/s]
    weight: float = 1.0
    priority: int = 1
    size: ClassVar[int] = 1
    name: ClassVar[str] = "level_palms"

    def error(self, robot: Any, references: Any = None) -> NDArray[np.float64]:
        palms = robot.palm_positions()
        return np.array([palms[1, 2] - palms[0, 2]])

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        return (robot.palm_jacobian["left"][2] - robot.palm_jacobian["right"][2])[None, :]

    def write(self, robot: Any, references: Any, error: NDArray[np.float64], rate: NDArray[np.float64]) -> None:
        error[:] = self.error(robot, references)  # rate: J·q̇ from the stack's one product, already ė
