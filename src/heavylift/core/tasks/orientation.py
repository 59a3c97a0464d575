"""A body frame's orientation task (:class:`OrientationTask`): the pelvis or the trunk held upright.

Not one of eq. 8's tasks; the legs issue adds it for a floating base. On the fixed-base model it
holds a trunk body's orientation (the pelvis is the fixed base there: its Jacobian is zero).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from heavylift.core.tasks.palm import orientation_error


@dataclass(frozen=True)
class OrientationTask:
    """A spring-damper on the orientation of the model's body ``body``: error
    e = ½ Σ_i r_i × r_d,i (:func:`~heavylift.core.tasks.palm.orientation_error`, axis·angle for small
    errors) [rad], Jacobian its angular rows J_ω (3 × n) [rad/s per rad/s].

    Attributes:
        body: the body's name in the controller's model (e.g. the trunk's last link).
        stiffness: eq. 8's [N·m/rad] x, y, z (force K·e − D·ė in the rows of the stack).
        damping: eq. 8's [N·m·s/rad] x, y, z.
        kp: a QP's acceleration gain [1/s²] (reference ω̇ = kp·e − kd·ω).
        kd: a QP's rate gain [1/s].
        weight: its weight in a QP's cost [-].
        priority: 1, the weighted cost (the only level the controllers solve).
        target: the desired rotation (3×3, world frame; default upright, the identity).
    """

    body: str
    stiffness: tuple[float, ...] = (0.0, 0.0, 0.0)
    damping: tuple[float, ...] = (0.0, 0.0, 0.0)
    kp: float = 100.0
    kd: float = 20.0
    weight: float = 10.0
    priority: int = 1
    target: NDArray[np.float64] = field(default_factory=lambda: np.eye(3), repr=False)
    size: ClassVar[int] = 3
    units: ClassVar[tuple[str, ...]] = ("rad",) * 3

    @property
    def name(self) -> str:
        return f"{self.body}_orientation"

    def error(self, robot: Any, references: Any = None) -> NDArray[np.float64]:
        """e = orientation error from the body's rotation to :attr:`target` [rad] at this tick's q."""
        return orientation_error(robot.body_rotation(self.body), self.target)

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        """J_ω of the body (3 × n), paper joint order, at this tick's q."""
        return robot.body_angular_jacobian(self.body)

    def write(self, robot: Any, references: Any, error: NDArray[np.float64], rate: NDArray[np.float64]) -> None:
        """This tick's error into ``error`` [rad]; ``rate`` (J_ω·q̇ from the stacked product, the
        target held still) is already ė [rad/s]."""
        error[:] = self.error(robot, references)
