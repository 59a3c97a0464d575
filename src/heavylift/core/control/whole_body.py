"""The whole-body controller of eq. 8: task-space springs at both palms and at the CoM.

    τ = Σ_hands J_eᵀ(K_tp·Δx_e − K_td·Δẋ_e) − C·q̇ + g_rob(q) + ε·g_obj + J_comᵀ(K_cp·Δx_com − K_cd·ẋ_com)

No inverse kinematics and no Jacobian inverse: only transposes. The controller's inputs are what a
real robot has, joint encoders and the base F/T wrench; the CoM reference comes from the planner
(eqs. 1–2), compensated for the estimated object mass (eq. 4) and smoothed (eq. 6).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, ClassVar, Sequence

import numpy as np
from numpy.typing import NDArray

from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.control.friction import FrictionCompensator
from heavylift.core.control.grip import GripRule, squeeze_capacity
from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.estimation.load_use import LoadUse, lever_share
from heavylift.core.model import RobotModel
from heavylift.core.control.reference_chain import ReferenceChain, UsesReferenceChain
from heavylift.core.planning.com_planners import ComPlanner, ZPlanner
from heavylift.core.tasks.palm import orientation_error as orientation_error  # re-exported: eq. 8's
from heavylift.core.tasks.stack import ComTask, PalmTask, PostureTask, TaskReferences, TaskStack
from heavylift.exceptions import ParameterError
from heavylift.core.constants import GRAVITY

if TYPE_CHECKING:
    from heavylift.core.control.protocol import ControllerParts, RunContext

SIDES = ("left", "right")


def _diag(name: str, values: tuple[float, ...] | list[float], size: int) -> NDArray[np.float64]:
    arr = np.asarray(values, dtype=float)
    if arr.shape != (size,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ParameterError(f"{name} must be {size} finite numbers >= 0, got {values!r}")
    return arr


@dataclass(frozen=True)
class ControllerGains:
    """Gains of eq. 8 (diagonals of the stiffness and damping matrices).

    Attributes:
        hand_stiffness: K_tp, position [N/m] x, y, z then orientation [N·m/rad] x, y, z.
        hand_damping: K_td, [N·s/m] ×3 then [N·m·s/rad] ×3.
        com_stiffness: K_cp [N/m] for CoM x, y, z.
        com_damping: K_cd [N·s/m] for CoM x, y, z.
        joint_damping: C [N·m·s/rad], one value for every joint.
        posture_stiffness: a weak joint-space spring towards the home pose [N·m/rad] (not in
            eq. 8: it picks one posture among the redundant ones, away from joint limits).
    """

    hand_stiffness: tuple[float, ...] = (3000.0, 1000.0, 3000.0, 150.0, 150.0, 150.0)
    hand_damping: tuple[float, ...] = (150.0, 80.0, 150.0, 6.0, 6.0, 6.0)
    com_stiffness: tuple[float, ...] = (6000.0, 1000.0, 1500.0)
    com_damping: tuple[float, ...] = (600.0, 150.0, 200.0)
    joint_damping: float = 2.0
    posture_stiffness: float = 5.0

    def __post_init__(self) -> None:
        _diag("controller.hand_stiffness", self.hand_stiffness, 6)
        _diag("controller.hand_damping", self.hand_damping, 6)
        _diag("controller.com_stiffness", self.com_stiffness, 3)
        _diag("controller.com_damping", self.com_damping, 3)
        if not (np.isfinite(self.joint_damping) and self.joint_damping >= 0):
            raise ParameterError(f"controller.joint_damping must be >= 0, got {self.joint_damping}")


@dataclass
class HandTargets:
    """Desired palm poses and velocities, world frame, keyed by side."""

    position: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    velocity: dict[str, NDArray[np.float64]] = field(default_factory=dict)
    rotation: dict[str, NDArray[np.float64]] = field(default_factory=dict)


def default_tasks(gains: ControllerGains) -> list[PalmTask | ComTask]:
    """Eq. 8's task list: each hold frame's (palm or forearm pad) spring-damper, then the CoM's."""
    palm = (tuple(gains.hand_stiffness), tuple(gains.hand_damping))
    return [PalmTask("left", *palm), PalmTask("right", *palm),
            ComTask(tuple(gains.com_stiffness), tuple(gains.com_damping))]


class WholeBodyController(UsesReferenceChain):
    """Eq. 8 with the CoM reference chain of eqs. 1–7 (:class:`~heavylift.core.control.reference_chain.ReferenceChain`),
    registered as ``controller.kind: jt`` (:mod:`heavylift.core.control.registry`).

    Args:
        robot: the controller's own model (fixed base, encoders in, quantities out).
        planner: the x planner (BPB, BP or fixed), or ``None`` for no CoM task at all.
        z_planner: the z planner of eq. 2 (used unfiltered, eq. 7).
        gains: the stiffness and damping diagonals.
        estimator: the base-F/T mass estimator.
        smoothing_tau: time constant τ of eq. 6 [s]; 0 feeds eq. 4 straight through.
        mass_compensation: apply eq. 4 with the estimated mass (False: x_ref = x_t).
        dt: control period [s].
        soft_start_s: the CoM spring fades in over this time after the first tick [s], so a
            robot switched on away from its CoM reference does not jolt its loose base.
        friction_compensator: the "friction compensator" of the paper's Sec. 3.3
            (:class:`heavylift.core.control.friction.FrictionCompensator`), added before saturation; None: off.
        load_estimator: the load's mass and CoM from the whole F/T wrench (issue 19), fed when
            :meth:`step` gets the wrench; None: not run.
        load_use: which uses of it the controller makes (:class:`heavylift.core.estimation.load_use.LoadUse`).
        grip: the squeeze from the mass estimate (:class:`heavylift.core.control.grip.GripRule`); None:
            the palm springs alone squeeze, as in the paper.
        tasks: the task list (:class:`~heavylift.core.tasks.stack.TaskStack`'s); default
            :func:`default_tasks`, eq. 8's. It needs the two palm tasks (they carry the feed-forward
            ε·g_obj) and the CoM task; any other task (e.g. an
            :class:`~heavylift.core.tasks.orientation.OrientationTask`) adds its rows.
    """

    kind: ClassVar[str] = "jt"
    #: eq. 8 adds no keys of its own to the summary
    summary_keys: ClassVar[tuple[str, ...]] = ()
    #: no ``controller.jt`` section: eq. 8's gains are the ``controller`` section's own
    settings_class: ClassVar[type | None] = None

    @classmethod
    def build(cls, parts: ControllerParts, settings: Any, context: RunContext) -> WholeBodyController:
        """Eq. 8 from the common parts (``settings``: None, eq. 8 has no section of its own), with the
        scenario's uses of the load estimate (issue 19)."""
        args, kwargs = parts.arguments()
        kwargs["load_use"] = context.load_use
        return cls(*args, **kwargs)

    def stats(self) -> dict[str, Any]:
        """The summary's keys of eq. 8: none beyond ``controller``."""
        return {"controller": self.kind}

    def __init__(
        self,
        robot: RobotModel,
        planner: ComPlanner | None,
        z_planner: ZPlanner,
        gains: ControllerGains,
        estimator: MassEstimator,
        smoothing_tau: float,
        mass_compensation: bool = True,
        dt: float = 0.001,
        soft_start_s: float = 0.5,
        friction_compensator: FrictionCompensator | None = None,
        load_estimator: LoadEstimator | None = None,
        load_use: LoadUse | None = None,
        grip: GripRule | None = None,
        tasks: Sequence[Any] | None = None,
    ) -> None:
        self.robot = robot
        self.grip = grip
        self.gains = gains
        self.dt = dt
        self.friction_compensator = friction_compensator
        #: eq. 8's reference chain (estimates, planners, eq. 4, eq. 6): the component every controller uses
        self.chain = ReferenceChain(robot, planner, z_planner, estimator, smoothing_tau, mass_compensation, dt,
                                    load_estimator, load_use)
        #: This tick's base F/T wrench (F [N], M [N·m]), set by the control loop before ``step``;
        #: eq. 8 reads only its F_z (the ``fz`` argument), the QP controller the whole wrench.
        self.ft_wrench: NDArray[np.float64] | None = None
        #: eq. 8's tasks: a list of task objects, stacked once (palms, CoM, then any added task)
        self.tasks = TaskStack(default_tasks(gains) if tasks is None else tasks)
        self._bind_stack()
        self._torque_low = -robot.torque_limit
        self._soft_start_ticks = max(1, int(round(soft_start_s / dt)))
        self._tick = 0
        #: Joint-space posture the posture spring pulls towards [rad] (default: the home pose).
        self.posture_task = PostureTask(gains.posture_stiffness, robot.home_pose())
        self.posture = self.posture_task.target
        self.tau = np.zeros(robot.num_joints)
        self.tau_unsaturated = np.zeros(robot.num_joints)
        #: vertical force commanded at each palm, springs and feed-forward, left/right [N]
        self.palm_force_z = np.zeros(2)
        #: vertical force of both palms' spring-dampers (eq. 8, without the ε·g_obj feed-forward),
        #: summed: the share of the object's weight the palms carry, as the controller commands it [N]
        self.palm_spring_z = 0.0
        #: the squeeze of the two pads this tick, [N]: the grip rule's demand, the arms' capacity at
        #: this pose and the force applied (NaN without a grip rule)
        self.squeeze = np.full(3, np.nan)
        if grip is not None:
            layout = robot.layout
            self._pad_normals = np.array([layout.palm_normal["left"], layout.palm_normal["right"]], dtype=float)
            self._arm_joints = np.arange(layout.spec.arm_joint_count)

    def _bind_stack(self) -> None:
        """The row views of :attr:`tasks` the tick uses, taken once (a slice per use costs as much
        as the arithmetic on it)."""
        stack = self.tasks
        missing = [name for name in TaskStack.LAYOUT if name not in stack.rows]
        if missing:
            raise ParameterError(f"eq. 8 needs the tasks {', '.join(missing)} in its stack")
        self._stiffness, self._damping = stack.stiffness, stack.damping
        self._error, self._rate = stack.error, stack.rate
        self._references = TaskReferences()
        self._jacobian = self.robot.jacobian
        self._left, self._right = stack.position_rows("left"), stack.position_rows("right")
        self._com = stack.rows["com"]
        self._left_z, self._right_z = self._left.start + 2, self._right.start + 2  # each palm's z row
        self._force = np.zeros(stack.size)  # K·Δx − D·Δẋ of every task row [N], [N·m]
        self._force_damping = np.zeros(stack.size)
        self._force_com = self._force[self._com]

    def reset(self) -> None:
        """Forget the smoothing state; the next tick starts the lag at the current reference."""
        self.chain.reset()
        self._tick = 0

    def step(
        self,
        q: NDArray[np.float64],
        qdot: NDArray[np.float64],
        ft_force_z: float,
        targets: HandTargets,
        epsilon: float,
        wrench: NDArray[np.float64] | None = None,
    ) -> NDArray[np.float64]:
        """One control tick: encoders and base F_z [N] in, saturated joint torques [N·m] out.

        ``epsilon`` is eq. 8's ε in [0, 1]: the share of the estimated object weight fed forward
        through the palms (0 before the pick-up; the sequencer ramps it to 1). ``wrench``, the
        whole F/T reading (F [N], M [N·m]), feeds the load estimator (default: :attr:`ft_wrench`,
        which the control loop sets every tick).
        """
        self.references(q, qdot, ft_force_z, targets, epsilon, wrench)
        return self.spring_torques(q, qdot, self.tau_unsaturated, self.tau)

    def references(
        self,
        q: NDArray[np.float64],
        qdot: NDArray[np.float64],
        ft_force_z: float,
        targets: HandTargets,
        epsilon: float,
        wrench: NDArray[np.float64] | None = None,
    ) -> None:
        """The first half of :meth:`step`: the model at ``q``, the estimates, the CoM reference chain
        (eqs. 1–7), the task errors and eq. 8's task-space forces (``palm_force_z``, the springs);
        the tick counter advances. :meth:`spring_torques` then gives eq. 8's torques."""
        robot = self.robot
        robot.update(q, qdot)
        chain = self.chain
        m_obj = chain.estimate(q, qdot, ft_force_z, self.ft_wrench if wrench is None else wrench)
        use = chain.load_use

        # All task errors in one vector (self.tasks: left palm 6, right palm 6, CoM 3, then any
        # added task), so the spring-dampers are one product with the stacked Jacobian: per-tick
        # cost is NumPy call overhead, not arithmetic, so fewer, larger operations keep the loop fast.
        palms = robot.palm_positions()
        estimate = chain.com_reference(palms, m_obj)  # eqs. 1-7
        refs = self._references
        refs.targets = targets
        refs.com_desired = chain.com_desired if chain.planner is not None else None
        err, rate = self._error, self._rate
        self._jacobian = self.tasks.update(robot, refs, qdot)  # each task's e and ė in its rows
        com_gain = 0.0
        if chain.planner is not None:
            com_gain = 1.0
            if self._tick < self._soft_start_ticks:
                s = self._tick / self._soft_start_ticks
                com_gain = s * s * (3.0 - 2.0 * s)

        force = self._force
        np.multiply(self._stiffness, err, out=force)
        np.multiply(self._damping, rate, out=self._force_damping)
        force -= self._force_damping
        self._force_com *= com_gain
        lz, rz = self._left_z, self._right_z
        self.palm_spring_z = float(force[lz] + force[rz])
        if use.lever_split:  # ε·g_obj by the lever rule from the load's CoM
            share = lever_share(estimate, palms[0], palms[1])
            weight = epsilon * m_obj * GRAVITY
            force[lz] += share * weight
            force[rz] += (1.0 - share) * weight
        else:
            weight = 0.5 * epsilon * m_obj * GRAVITY  # ε·g_obj, shared by the palms
            force[lz] += weight
            force[rz] += weight
        self.palm_force_z[0], self.palm_force_z[1] = force[lz], force[rz]
        self._tick += 1

    def spring_torques(self, q: NDArray[np.float64], qdot: NDArray[np.float64],
                       unsaturated: NDArray[np.float64], out: NDArray[np.float64]) -> NDArray[np.float64]:
        """Eq. 8's torques [N·m] from this tick's :meth:`references`: before saturation into
        ``unsaturated``, saturated into ``out`` (returned)."""
        robot = self.robot
        tau = self._jacobian.T @ self._force
        tau += robot.gravity
        tau -= self.gains.joint_damping * qdot
        if self.posture_task.stiffness > 0:
            tau += self.posture_task.torque(q)  # stiffness·(q_target − q)
        if self.grip is not None:
            self._grip_squeeze(tau)

        if self.friction_compensator is not None:  # friction compensation (heavylift.core.control.friction), Sec. 3.3
            tau += self.friction_compensator.torque(qdot, tau, robot, 0.5 * self.mass_estimate * GRAVITY)
        unsaturated[:] = tau
        np.minimum(np.maximum(tau, self._torque_low, out=out), robot.torque_limit, out=out)
        return out

    def _grip_squeeze(self, tau: NDArray[np.float64]) -> None:
        """Replace the springs' squeeze in ``tau`` [N·m] by the grip rule's force (docs/grasp.md).

        The squeeze is the mean inward force of the two pads along their outward normals n_l, n_r;
        its joint torques per newton are b = J_lᵀ·n_l + J_rᵀ·n_r. Once the pads are blocked short of
        their targets (the inward error past ``d_0``, fully past ``2·d_0``) the rule's force N takes
        over from the springs' s: τ += (N − s)·b. N is capped by what the arm joints can add to
        their static load (g(q) and the pads' vertical forces) within their limits.
        """
        grip, robot, force = self.grip, self.robot, self._force
        assert grip is not None
        normals = np.einsum("kij,kj->ki", robot.palm_rotations(), self._pad_normals)
        left, right = self._left, self._right
        depth = 0.5 * float(self._error[left] @ normals[0] + self._error[right] @ normals[1])
        spring = 0.5 * float(force[left] @ normals[0] + force[right] @ normals[1])
        band = grip.settings.contact_band
        blend = min(max((depth - band) / band, 0.0), 1.0)
        demand = grip.update(self.mass_estimate, blend >= 1.0)
        jac = self._jacobian
        unit = jac[left].T @ normals[0] + jac[right].T @ normals[1]
        share = 0.5 * max(self.mass_estimate, 0.0) * GRAVITY  # each pad's half of the estimated weight [N]
        static = robot.gravity + share * (jac[self._left_z] + jac[self._right_z])
        arms = self._arm_joints
        capacity = squeeze_capacity(static[arms], unit[arms], robot.torque_limit[arms], grip.settings.torque_headroom)
        applied = grip.apply(capacity)
        squeeze = (1.0 - blend) * spring + blend * applied
        tau += (squeeze - spring) * unit
        force[left] += (squeeze - spring) * normals[0]
        force[right] += (squeeze - spring) * normals[1]
        self.squeeze[0], self.squeeze[1], self.squeeze[2] = demand, capacity, squeeze
