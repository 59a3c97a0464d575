"""A palm's pose task of eq. 8 (:class:`PalmTask`) and the orientation error it uses."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray


def orientation_error(rotation: NDArray[np.float64], desired: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotation-vector-like error from ``rotation`` to ``desired`` (both 3x3, world frame) [rad].

    ½ Σ_i r_i × r_d,i over the frame axes: equals axis·angle for small errors and keeps the
    right sign up to 180°, without trigonometric functions.
    """
    return 0.5 * np.cross(rotation.T, desired.T).sum(axis=0)


@dataclass(frozen=True)
class PalmTask:
    """One palm's pose spring-damper of eq. 8: error e = (p_d − p, ½·vee(R_d Rᵀ − R R_dᵀ)),
    rate ė = J_palm·q̇ − ṗ_d; force K_tp·e − K_td·ė.

    Attributes:
        side: ``"left"`` or ``"right"``.
        stiffness: K_tp, position [N/m] x, y, z then orientation [N·m/rad] x, y, z.
        damping: K_td, [N·s/m] ×3 then [N·m·s/rad] ×3.
    """

    side: str
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    size: ClassVar[int] = 6
    units: ClassVar[tuple[str, ...]] = ("m",) * 3 + ("rad",) * 3

    @property
    def name(self) -> str:
        return f"{self.side}_palm"

    def error(self, robot: Any, targets: Any) -> NDArray[np.float64]:
        """e = (p_d − p, orientation error) [m, rad] of this palm on ``robot`` (a
        :class:`heavylift.core.model.RobotModel` at this tick's q) to ``targets`` (a
        :class:`heavylift.core.control.whole_body.HandTargets`)."""
        k = 0 if self.side == "left" else 1
        position = np.asarray(targets.position[self.side], dtype=float) - robot.palm_positions()[k]
        return np.concatenate([position, orientation_error(robot.palm_rotations()[k], targets.rotation[self.side])])

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        """J_palm (6 × n) at this tick's q: the task's rows of the model's stacked Jacobian."""
        return robot.palm_jacobian[self.side]

    def target_velocity(self, targets: Any) -> NDArray[np.float64]:
        """ṗ_d and a zero angular rate (the targets' rotations are held) [m/s, rad/s]."""
        return np.concatenate([np.asarray(targets.velocity[self.side], dtype=float), np.zeros(3)])
