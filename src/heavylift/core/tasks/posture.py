"""The joint posture task (:class:`PostureTask`): not in eq. 8, it picks one posture among the redundant ones."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class PostureTask:
    """A weak joint-space spring towards ``target`` (not in eq. 8: it picks one posture among the
    redundant ones, away from joint limits): τ = stiffness·(q_target − q) [N·m]. Its Jacobian is
    the identity, so it is added in joint space, not stacked.

    Attributes:
        stiffness: [N·m/rad], one value for every joint.
        target: the joint posture [rad] (a view the controller may move).
    """

    stiffness: float
    target: NDArray[np.float64] = field(repr=False)
    name: ClassVar[str] = "posture"

    def error(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """e = q_target − q [rad]."""
        return self.target - q

    def torque(self, q: NDArray[np.float64]) -> NDArray[np.float64]:
        """τ = stiffness·(q_target − q) [N·m] (its Jacobian is the identity)."""
        return self.stiffness * (self.target - q)
