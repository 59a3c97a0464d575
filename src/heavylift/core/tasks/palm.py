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


_VEE_ROW, _VEE_COL = np.array([2, 0, 1]), np.array([1, 2, 0])  # vee(S) of a skew S: (S_32, S_13, S_21)


@dataclass(frozen=True)
class PalmTask:
    """One hold frame's pose spring-damper of eq. 8: error e = (p_d − p, ½·vee(R_d Rᵀ − R R_dᵀ)),
    rate ė = J_palm·q̇ − ṗ_d; force K_tp·e − K_td·ė. The frame is the model's hold frame of
    ``side``: the palm centre, or the forearm pad with ``grasp.hold: forearms`` (the robot's
    layout names it; :func:`heavylift.core.model.layout_for`).

    Attributes:
        side: ``"left"`` or ``"right"``.
        stiffness: K_tp, position [N/m] x, y, z then orientation [N·m/rad] x, y, z.
        damping: K_td, [N·s/m] ×3 then [N·m·s/rad] ×3.
        weight: the task's weight in a QP's cost (TSID's; the QP controller sets its palms' from
            ``controller.qp.palm_weight``) [-].
        priority: 1, the weighted cost (the only level the controllers solve; TSID's 0 would be a
            hard equality).
    """

    side: str
    stiffness: tuple[float, ...]
    damping: tuple[float, ...]
    weight: float = 1.0
    priority: int = 1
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

    def write(self, robot: Any, references: Any, error: NDArray[np.float64], rate: NDArray[np.float64]) -> None:
        """This tick's error into ``error`` (its 6 rows) [m, rad] and ``rate`` (its rows, holding
        J_palm·q̇ from the stacked product) made ė = J_palm·q̇ − ṗ_d [m/s, rad/s]; ``references``:
        :class:`heavylift.core.tasks.stack.TaskReferences` (its ``targets``). The same operations as
        :meth:`error`'s position, the orientation as ½·vee(R_d Rᵀ − R R_dᵀ) (eq. 8's arithmetic)."""
        targets = references.targets
        k = 0 if self.side == "left" else 1
        np.subtract(targets.position[self.side], robot.palm_positions()[k], out=error[:3])
        mixed = np.matmul(targets.rotation[self.side], robot.palm_rotations()[k].T)
        mixed -= mixed.T
        error[3:] = 0.5 * mixed[_VEE_ROW, _VEE_COL]
        rate[:3] -= targets.velocity[self.side]

    def target_velocity(self, targets: Any) -> NDArray[np.float64]:
        """ṗ_d and a zero angular rate (the targets' rotations are held) [m/s, rad/s]."""
        return np.concatenate([np.asarray(targets.velocity[self.side], dtype=float), np.zeros(3)])


class PalmPair:
    """The left and right palm tasks written together, in the robot model's layout (left palm's 6
    rows, then the right's): :meth:`PalmTask.write`'s operations on both at once, the two rotation
    errors by one batched product, so a tick pays the NumPy calls once (≈ 15 µs a tick less on
    kist19 than two :meth:`PalmTask.write`; the same numbers, element by element).

    Args:
        error: the stack's error vector; its first 12 rows are the two palms'.
        rate: the stack's rate vector, laid out as ``error``.
    """

    def __init__(self, error: NDArray[np.float64], rate: NDArray[np.float64]) -> None:
        self._err_left, self._err_right = error[0:3], error[6:9]
        self._rate_left, self._rate_right = rate[0:3], rate[6:9]
        self._error = error
        self._rot_rows = np.array([[3, 4, 5], [9, 10, 11]])
        self._rotation_key: tuple[int, int] | None = None
        self._rotations = np.zeros((2, 3, 3))

    def _desired_rotations(self, targets: Any) -> NDArray[np.float64]:
        """The two desired rotations stacked (2×3×3), rebuilt only when the targets change."""
        left, right = targets.rotation["left"], targets.rotation["right"]
        key = (id(left), id(right))
        if key != self._rotation_key:
            self._rotations[0], self._rotations[1] = left, right
            self._rotation_key = key
        return self._rotations

    def write(self, robot: Any, references: Any) -> None:
        """Both palms' errors (position, ½·vee(R_d Rᵀ − R R_dᵀ)) and rates (J·q̇ − ṗ_d) in their rows."""
        targets = references.targets
        palms = robot.palm_positions()
        np.subtract(targets.position["left"], palms[0], out=self._err_left)
        np.subtract(targets.position["right"], palms[1], out=self._err_right)
        mixed = np.matmul(self._desired_rotations(targets), robot.palm_rotations().transpose(0, 2, 1))
        mixed -= mixed.transpose(0, 2, 1)
        self._error[self._rot_rows] = 0.5 * mixed[:, _VEE_ROW, _VEE_COL]
        self._rate_left -= targets.velocity["left"]
        self._rate_right -= targets.velocity["right"]
