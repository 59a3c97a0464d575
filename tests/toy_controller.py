"""A toy controller for docs/extending.md: the palms' spring-dampers of eq. 8 and gravity
compensation, no CoM task — what a new controller needs to plug in, in one file.

Registered by one line, ``CONTROLLERS["palms_only"] = PalmsOnlyController``
(:data:`heavylift.core.control.registry.CONTROLLERS`); a scenario picks it with
``controller.kind: palms_only``. It runs eq. 8's reference chain
(:class:`~heavylift.core.control.reference_chain.ReferenceChain`), so the log's estimate and CoM
reference are filled as for eq. 8, and it answers what the loop, the log and the safety layer ask
(:class:`~heavylift.core.control.protocol.Controller`).

    τ = Σ_palms J_eᵀ(K_tp·Δx_e − K_td·Δẋ_e) + g(q) − C·q̇ + k_post·(q_home − q) + ε·m̂·g/2 per palm
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import ControllerParts, RunContext
from heavylift.core.control.reference_chain import ReferenceChain, UsesReferenceChain
from heavylift.core.control.settings import in_range
from heavylift.core.control.whole_body import GRAVITY, HandTargets
from heavylift.core.tasks.stack import ComTask, PalmTask, PostureTask, TaskStack


@dataclass(frozen=True)
class PalmsOnlySettings:
    """The ``controller.palms_only.*`` keys: each field's default and range, the one place."""

    spring_scale: float = in_range(1.0, 0.0, 2.0)  # the palm springs' K and D times this [-]


class PalmsOnlyController(UsesReferenceChain):
    """Eq. 8's palm springs without the CoM task (the toy of docs/extending.md)."""

    kind: ClassVar[str] = "palms_only"
    summary_keys: ClassVar[tuple[str, ...]] = ("palms_only_ticks",)
    settings_class: ClassVar[type | None] = PalmsOnlySettings  # its controller.palms_only section

    @classmethod
    def build(cls, parts: ControllerParts, settings: PalmsOnlySettings, context: RunContext) -> PalmsOnlyController:
        return cls(parts, settings)

    def __init__(self, parts: ControllerParts, settings: PalmsOnlySettings = PalmsOnlySettings()) -> None:
        self.settings = settings
        robot, gains = parts.robot, parts.gains
        self.robot, self.dt = robot, parts.dt
        self.chain = ReferenceChain(robot, parts.planner, parts.z_planner, parts.estimator, parts.smoothing_tau,
                                    parts.mass_compensation, parts.dt, parts.load_estimator)
        scale = settings.spring_scale
        palm = (tuple(scale * k for k in gains.hand_stiffness), tuple(scale * d for d in gains.hand_damping))
        self.tasks = TaskStack([PalmTask("left", *palm), PalmTask("right", *palm),
                                ComTask((0.0,) * 3, (0.0,) * 3)])  # the CoM rows, unused
        self.posture_task = PostureTask(gains.posture_stiffness, robot.home_pose())
        self.posture = self.posture_task.target
        self.joint_damping = gains.joint_damping
        self.ft_wrench: NDArray[np.float64] | None = None
        self.palm_force_z = np.zeros(2)
        self.palm_spring_z = 0.0
        self.squeeze = np.full(3, np.nan)
        self.ticks = 0

    def step(self, q: NDArray[np.float64], qdot: NDArray[np.float64], ft_force_z: float, targets: HandTargets,
             epsilon: float, wrench: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        robot, stack = self.robot, self.tasks
        robot.update(q, qdot)
        m_obj = self.chain.estimate(q, qdot, ft_force_z, self.ft_wrench if wrench is None else wrench)
        self.chain.com_reference(robot.palm_positions(), m_obj)  # logged; this toy tracks no CoM
        tau = robot.gravity - self.joint_damping * qdot + self.posture_task.torque(q)
        for k, task in enumerate(stack.tasks[:2]):  # the palms' tasks: error and Jacobian from each
            rows, jac = stack.rows[task.name], task.jacobian(robot)
            rate = jac @ qdot - task.target_velocity(targets)
            force = stack.stiffness[rows] * task.error(robot, targets) - stack.damping[rows] * rate
            self.palm_force_z[k] = force[2] + 0.5 * epsilon * m_obj * GRAVITY
            force[2] = self.palm_force_z[k]
            tau += jac.T @ force
        self.palm_spring_z = float(self.palm_force_z.sum() - epsilon * m_obj * GRAVITY)
        self.ticks += 1
        return np.clip(tau, -robot.torque_limit, robot.torque_limit)

    def reset(self) -> None:
        self.chain.reset()

    def stats(self) -> dict[str, Any]:
        return {"controller": self.kind, "palms_only_ticks": self.ticks}
