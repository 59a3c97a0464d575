"""A constrained QP inverse-dynamics whole-body controller beside eq. 8 (``controller.kind: qp``).

Per 1 ms tick one dense QP over the joint accelerations q̈ [rad/s²] (torques eliminated through
the fixed-base inverse dynamics, :mod:`heavylift.core.control.qp.problem`):

    min_q̈  Σ_tasks w·‖J·q̈ + J̇·q̇ − a_ref‖² + w_post·‖q̈ − a_post‖² + Σ_j (w_τ + w_e/τ_max,j²)·τ_j(q̈)²
    s.t.   −τ_max ≤ M·q̈ + h + Σ J_pᵀ·f_p ≤ τ_max                  (torque limits)
           q̈_low ≤ q̈ ≤ q̈_high                                       (joint range and speed over a horizon)
           ZMP(q̈) inside the support polygon shrunk by a margin     (linear momentum rate)

The tasks are eq. 8's: both palms (6D) and the CoM, whose reference comes from the very same
planner chain (eqs. 1–7: planner, eq. 4 with the F/T mass estimate, eq. 6 smoothing), plus a
posture task; each with a PD reference acceleration a_ref = ẍ_d + K_p·e − K_d·ė. The controller
is a :class:`~heavylift.core.control.whole_body.WholeBodyController` that first runs the first half of its
eq. 8 tick (:meth:`~heavylift.core.control.whole_body.WholeBodyController.references`: the estimator, the
CoM reference chain, the task errors), then solves; eq. 8's torques are computed only for a tick
whose solve failed. The assembly is one compiled kernel (:mod:`heavylift.core.control.qp.kernel`).

The squeeze of Table 1: the palm targets lie past the box faces and a blocked palm cannot reach
them, so an acceleration task alone would squeeze only by the arm's small apparent inertia. The
part of a palm's position error beyond a dead band d_0 (1 cm) is taken out of its acceleration
task and turned into eq. 8's spring force f = K_tp·(excess) that the palm applies on the box,
fed forward as J_pᵀ·f inside the inverse dynamics (the box pushes back with −f): the squeeze of
eq. 8, and the spring that carries a load not yet fed forward. The springs are scaled down to
what the joints can give after gravity and the weight (``qp.torque_headroom``). In free motion
the error stays below d_0, so nothing changes there. Likewise a palm's orientation error beyond
θ_0 (``qp.rotation_deadband``, 0.05 rad) becomes eq. 8's rotational spring, fed forward as J_ωᵀ·m:
an acceleration task resists an unmodelled moment on a light wrist only by the wrist's inertia
times its gain (docs/qp.md). The estimated object weight is fed forward
as in eq. 8 (ε·m̂·g, half per palm), and then also as a point mass m̂/2 at each palm in M;
``qp.load_feedforward: estimate`` feeds the whole estimate from the start instead.

An infeasible solve is solved again without the simple bounds on q̈ (the joint range and speed rows),
keeping the torque and ZMP rows; if that fails too, eq. 8's torques serve that tick. Both are
counted in the summary (``qp_relaxed_solves``, ``qp_solve_failures``) and logged.
"""

from __future__ import annotations

import logging
import math
import time
import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.grip import squeeze_capacity
from heavylift.core.control.settings import count_in, in_range, not_a_key, one_of, share, up_to, vector_in
from heavylift.core.control.whole_body import GRAVITY, HandTargets, WholeBodyController
from heavylift.core.control.qp.problem import FixedBaseDynamics, ZmpRows, support_halfspaces, zmp_of_acceleration
from heavylift.core.control.qp.solve import NO_BOUND, QpSolver
from heavylift.core.control.qp.workspace import QpWorkspace
from heavylift.core.smoothing import FirstOrderLag
from heavylift.core.tasks.stack import ComTask, PalmTask
from heavylift.core.estimation.zmp import zmp_from_wrench
from heavylift.exceptions import ConfigError
from heavylift.robots.support import SupportRegion

if TYPE_CHECKING:
    from heavylift.core.control.protocol import ControllerParts, RunContext

log = logging.getLogger(__name__)

#: The dense qpsolvers back-ends ``controller.qp.solver`` accepts.
QP_SOLVERS = ("daqp", "proxqp", "quadprog")


@dataclass(frozen=True)
class QpSettings:
    """The QP controller's weights, gains and constraints (the ``controller.qp.*`` keys: each field's
    default and range are here, :mod:`heavylift.core.control.settings`; the scenario reads them).

    Attributes:
        solver: qpsolvers back-end name.
        palm_kp, palm_kd: PD gains of the palm position task [1/s², 1/s].
        palm_rot_kp, palm_rot_kd: PD gains of the palm orientation task [1/s², 1/s].
        com_kp, com_kd: PD gains of the CoM task [1/s², 1/s].
        posture_kp, posture_kd: PD gains of the posture task [1/s², 1/s].
        palm_weight, posture_weight: task weights (dimensionless); com_weight: x, y, z (the z
            reference of eq. 2 is a wish the palms' heights fight, weighted low as eq. 8's K_cp,z).
        trunk_posture_factor: the posture weight of the mapping's trunk joints is
            ``posture_weight`` times this [-] (1: every joint alike); > 1 holds the trunk near its
            pose harder than the arms, whose long lever would otherwise make a trunk joint the
            cheapest way to move a palm (docs/qp.md, G1).
        torque_weight: w_τ, weight of ‖τ‖² [1/(N·m)²: task units per (N·m)²].
        effort_weight: w_e, weight of the effort Σ_j (τ_j/τ_max,j)² [-: task units at every joint's
            full torque]; with ``torque_weight`` the cost's per-joint weight w_τ + w_e/τ_max,j²
            on τ_j² (docs/qp.md, "Torque effort and CoM weight").
        zmp_margin: the support region is shrunk by this [m]: the balance watch's pause margin
            (``safety.balance.zmp_pause_margin_m``), one rule for both (docs/qp.md).
        polygon_sides: edges of the polygon inscribed in a shrunk support disk.
        horizon_s: horizon of the joint range bounds [s] (with ``joint_deceleration`` > 0 that of
            the speed limit and of a joint's recovery only).
        joint_deceleration: D, the deceleration [rad/s²] the joint range bounds leave a joint to
            stop in range (viability, Del Prete RA-L 2018:
            :func:`~heavylift.core.control.qp.problem.braking_limit`); 0: the horizon rule (the range
            reached after ``horizon_s``), which lets a joint arrive at its stop with speed
            (docs/qp.md, "circle g1").
        joint_velocity: joint speed limit [rad/s].
        squeeze_deadband: d_0, inward palm error left to the acceleration task [m].
        rotation_deadband: θ_0, palm orientation error left to the acceleration task [rad]; the
            excess becomes eq. 8's rotational spring K_tp,rot·(excess), fed forward (an
            unmodelled moment on a light wrist, which the acceleration task resists only with
            the wrist's tiny inertia times its gain, docs/qp.md).
        load_feedforward: ``estimate``: the palms always carry the F/T estimate m̂·g in the
            inverse dynamics; ``epsilon``: only eq. 8's share ε·m̂·g. (The ZMP rows always count
            the load: it pulls on the palms whether it is fed forward or not.)
        torque_headroom: share of the torque limit the palm springs may fill (the rest is
            left to the accelerations) [-].
        zmp_observer_hz: cut-off of the measured-minus-predicted ZMP correction [Hz]; 0: off
            (the default: holding the F/T ZMP itself at the edge tips the quick lift, README).
        zmp_observer_limit: largest correction [m].
        load_cutoff_hz: cut-off of the low-pass on the F/T load counted in the ZMP rows [Hz].
    """

    solver: str = one_of("daqp", QP_SOLVERS)
    palm_kp: float = in_range(400.0, 0.0, 1e5, " 1/s²")
    palm_kd: float = in_range(40.0, 0.0, 1e4, " 1/s")
    palm_rot_kp: float = in_range(400.0, 0.0, 1e5, " 1/s²")
    palm_rot_kd: float = in_range(40.0, 0.0, 1e4, " 1/s")
    com_kp: float = in_range(100.0, 0.0, 1e5, " 1/s²")
    com_kd: float = in_range(20.0, 0.0, 1e4, " 1/s")
    posture_kp: float = in_range(25.0, 0.0, 1e5, " 1/s²")
    posture_kd: float = in_range(10.0, 0.0, 1e4, " 1/s")
    palm_weight: float = in_range(1.0, 0.0, 1e6)
    com_weight: tuple[float, float, float] = vector_in((1.0, 1.0, 0.05), 0.0, 1e6)
    posture_weight: float = up_to(1e-3, 1e6)
    trunk_posture_factor: float = up_to(1.0, 1e6)
    torque_weight: float = in_range(0.0, 0.0, 1e6, " 1/(N·m)²")
    effort_weight: float = in_range(0.0, 0.0, 1e6)
    polygon_sides: int = count_in(32, 3, 256)
    horizon_s: float = up_to(0.1, 10.0, " s")
    joint_deceleration: float = in_range(0.0, 0.0, 1e4, " rad/s²")
    joint_velocity: float = up_to(4.0, 100.0, " rad/s")
    squeeze_deadband: float = in_range(0.01, 0.0, 1.0, " m")
    rotation_deadband: float = in_range(0.05, 0.0, 3.15, " rad")
    load_cutoff_hz: float = up_to(30.0, 500.0, " Hz")
    zmp_observer_hz: float = in_range(0.0, 0.0, 500.0, " Hz")
    zmp_observer_limit: float = in_range(0.05, 0.0, 1.0, " m")
    torque_headroom: float = share(0.9)
    load_feedforward: str = one_of("epsilon", ("estimate", "epsilon"), "estimate or epsilon")
    zmp_margin: float = not_a_key(0.015)  # the balance watch's pause margin, set by build()


class QpController(WholeBodyController):
    """The QP whole-body controller; the constructor's extra arguments are the support region
    (:class:`~heavylift.robots.support.SupportRegion`: the plate's disk or the soles' polygon)
    and the :class:`QpSettings`. Everything else is eq. 8's.

    Task rows come from eq. 8's :class:`~heavylift.core.tasks.stack.TaskStack` (``self.tasks``), sizes
    from the model: nothing here knows the robot. Every matrix of the QP is allocated once and
    refilled in place each tick by one compiled call (:func:`heavylift.core.control.qp.kernel.fill_qp_packed`
    on the :class:`~heavylift.core.control.qp.workspace.QpWorkspace`, one buffer holding them all: in
    NumPy the tick's cost was ≈ 60 calls' overhead, not arithmetic).
    """

    kind: ClassVar[str] = "qp"
    summary_keys: ClassVar[tuple[str, ...]] = ("qp_solver", "qp_solve_failures", "qp_relaxed_solves", "qp_solve_us")
    #: the ``controller.qp.*`` keys
    settings_class: ClassVar[type] = QpSettings

    @classmethod
    def build(cls, parts: ControllerParts, settings: Any, context: RunContext) -> QpController:
        """The QP from the common parts; its ZMP margin is the balance watch's pause margin (one rule
        for both), its support the plate's disk or the soles' polygon. The QP handles the load itself:
        it takes no :class:`~heavylift.core.estimation.load_use.LoadUse`."""
        args, kwargs = parts.arguments()
        settings = dataclasses.replace(settings, zmp_margin=float(context.zmp_margin))
        return cls(*args, support=context.support, settings=settings, **kwargs)

    def __init__(self, *args: Any, support: SupportRegion, settings: QpSettings, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        import qpsolvers

        # imported here, not with the module: the scenario schema imports QpSettings, and numba's
        # import (≈ 1 s) should not be paid by every eq. 8 run
        from heavylift.core.control.qp.kernel import fill_qp_packed, qp_torques_packed

        self.settings = s = settings
        if s.solver not in qpsolvers.available_solvers:
            raise ConfigError(f"controller.qp.solver: {s.solver!r} is not installed "
                              f"(available: {', '.join(qpsolvers.available_solvers)})")
        robot, stack = self.robot, self.tasks
        n = len(robot.q)
        self._n = n
        self.dynamics = FixedBaseDynamics(robot)
        try:
            self.zmp = ZmpRows(*support_halfspaces(support, s.zmp_margin, s.polygon_sides))
        except ValueError as err:
            raise ConfigError(f"safety.balance.zmp_pause_margin_m (the QP's ZMP margin): {err}") from None
        k = len(self.zmp.offsets)
        # the task rows, from eq. 8's task stack
        sides = ("left", "right")
        self._pos_rows = [stack.position_rows(side) for side in sides]
        self._com_rows = stack.rows["com"]
        rows = stack.size
        # every array the compiled tick reads or writes and the controller owns: views into one
        # buffer (heavylift.core.control.qp.workspace), so a tick's compiled call takes 15 arguments, not 39
        self.workspace = ws = QpWorkspace(n, rows, k)
        # the kernel's packed constants (heavylift.core.control.qp.kernel): rows K_p, K_d, weights (by
        # a loop over the task list, :meth:`_task_gains`); the springs' and the joints' torque limits
        self._gains = ws.gains
        kp, kd, weights = self._gains
        for task in stack.tasks:
            rows_of = stack.rows[task.name]
            kp[rows_of], kd[rows_of], weights[rows_of] = self._task_gains(task)
        # eq. 8's translational and rotational hand stiffness, K_tp [N/m] and K_tp,rot [N·m/rad]
        self._palm_stiffness = ws.stiffness
        ws.stiffness[:] = np.asarray(self.gains.hand_stiffness[:6], dtype=float)
        self._limits = ws.limits
        ws.limits[:] = np.vstack([s.torque_headroom * robot.torque_limit, robot.torque_limit])
        rot_starts = [stack.rotation_rows(side)[0] for side in sides]
        self._rows = ws.rows
        ws.rows[:] = (self._pos_rows[0].start, self._pos_rows[1].start, self._com_rows.start, 0, 0, *rot_starts)
        self._par = ws.par
        # the torque cost's weight per joint [1/(N·m)²]: w_τ + w_e/τ_max,j²
        limit = robot.torque_limit
        ws.tau_w[:] = s.torque_weight + s.effort_weight * np.divide(
            1.0, np.square(limit), out=np.zeros(n), where=np.isfinite(limit) & (limit > 0))
        ws.par[:] = (self.dt, s.squeeze_deadband, 0.0, 0.0, 0.0, 1.0, s.posture_kp, s.posture_kd,
                     1.0 if np.any(ws.tau_w > 0) else 0.0, robot.mass, s.joint_velocity, s.horizon_s, GRAVITY,
                     s.rotation_deadband, s.joint_deceleration)
        # the posture weight per joint: the mapping's trunk joints (robot.layout.spec.trunk) scaled
        trunk = set(robot.layout.spec.trunk)
        self._posture_weights = ws.post_w
        ws.post_w[:] = [s.posture_weight * (s.trunk_posture_factor if name in trunk else 1.0)
                        for name in robot.joint_names]
        ws.nnr[:] = self.zmp.nnr
        ws.joint_range[:] = robot.joint_range  # the model's joint range [rad], constant
        self._vel_prev = ws.v_prev
        self._com_desired_prev = ws.com_prev
        self.tau_fallback = np.zeros(n)
        #: The mass the palms carry now, for the ZMP rows [kg]: the F/T's F_z minus the robot's
        #: weight, low-passed at ``load_cutoff_hz`` (the estimator's 2 Hz would lag the ZMP).
        self.load_mass = 0.0
        self._load_lag = FirstOrderLag.from_cutoff(s.load_cutoff_hz, self.dt, initial=0.0)
        #: Diagnostics of the last tick: reference accelerations of the task rows [m/s², rad/s²],
        #: J̇·q̇ [m/s²], posture reference [rad/s²], the palm wrenches fed forward (2×3) [N].
        self.task_acceleration = ws.acc
        self.task_bias = ws.bias
        self.posture_acceleration = ws.post
        self.palm_force = ws.force
        self.palm_moment = ws.moment  # eq. 8's rotational spring beyond θ_0 [N·m]
        self.qddot = ws.qddot
        self.last_solved = False
        self.spring_scale = 1.0
        #: Low-passed measured-minus-predicted ZMP that shifts the constraint [m].
        self.zmp_disturbance = np.zeros(2)
        self._zmp_predicted: NDArray[np.float64] | None = None
        self._zmp_force_z = robot.mass * GRAVITY
        self._zmp_load = np.zeros(2)
        self._observer_gain = 1.0 - math.exp(-2.0 * math.pi * s.zmp_observer_hz * self.dt)
        # the QP, allocated once: cost H, f; A = [M; G_zmp]; lower/upper = [q̈ bounds; torque rows; ZMP rows]
        self.solver = QpSolver(s.solver, n, n + k)
        self.H, self.f, self.A = ws.H, ws.f, ws.A
        self.lower, self.upper = ws.lower, ws.upper
        self.lower[:] = NO_BOUND
        self.offset = ws.offset  #: τ = M_eff·q̈ + offset [N·m]
        self.mass_matrix = ws.M  #: M_eff: M plus the held object's point masses [kg·m²]
        self._jac_prev = ws.jac_prev
        self._jac_started = False
        self._err, self._rate_qp = ws.err, ws.rate
        self._spring = ws.spring
        self._load = np.zeros(2)
        self._fill_qp, self._qp_torques = fill_qp_packed, qp_torques_packed
        self._ws_data, self._ws_index = ws.data, ws.index
        #: ticks eq. 8's torques were used (the QP failed, relaxed too) and when [s]
        self.solve_failures = 0
        self.failure_times: list[float] = []
        #: ticks solved only with the joint-range rows dropped (:meth:`_solve_relaxed`) and when [s]
        self.relaxed_solves = 0
        self.relaxed_times: list[float] = []
        self._solve_us: list[float] = []

    def _task_gains(self, task: Any) -> tuple[Any, Any, Any]:
        """A task's QP rows' K_p [1/s²], K_d [1/s] and weight: eq. 8's palms and CoM from
        ``controller.qp.*`` (the palms' position then orientation gains; the CoM's weight 0 without
        a planner), any other task from its own ``kp``, ``kd`` and ``weight``."""
        s = self.settings
        if isinstance(task, PalmTask):
            return ((s.palm_kp,) * 3 + (s.palm_rot_kp,) * 3, (s.palm_kd,) * 3 + (s.palm_rot_kd,) * 3,
                    s.palm_weight)
        if isinstance(task, ComTask):
            return s.com_kp, s.com_kd, s.com_weight if self.planner is not None else 0.0
        return task.kp, task.kd, task.weight

    # -- the tick -------------------------------------------------------------------------------
    def step(self, q: NDArray[np.float64], qdot: NDArray[np.float64], ft_force_z: float,
             targets: HandTargets, epsilon: float, wrench: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """One tick: eq. 8's reference chain, then the QP (eq. 8's torques if it fails); torques [N·m] out."""
        self.references(q, qdot, ft_force_z, targets, epsilon, wrench)  # eq. 8's chain, not its torques
        est = self.estimator
        raw = (ft_force_z - est.bias) / GRAVITY - est.robot_mass
        self.load_mass = est.estimate if est.frozen else max(0.0, self._load_lag.step(raw))
        self.assemble(targets, epsilon)
        start = time.perf_counter()
        try:
            x = self.solver.solve(self.H, self.f, self.A, self.lower, self.upper)
        except Exception as err:  # a back-end error is a failed tick, not a crash of the loop
            log.debug("QP solver %s raised %s", self.settings.solver, err)
            x = None
        robot, friction = self.robot, self.friction_compensator
        solved = x is not None and self._qp_torques(self._ws_data, self._ws_index, x, self._torque_low,
                                                    robot.torque_limit, self.tau_unsaturated, self.tau,
                                                    friction is None)
        if not solved:
            x = self._solve_relaxed()
            solved = x is not None and self._qp_torques(self._ws_data, self._ws_index, x, self._torque_low,
                                                        robot.torque_limit, self.tau_unsaturated, self.tau,
                                                        friction is None)
            if solved:
                self.relaxed_solves += 1
                self.relaxed_times.append((self._tick - 1) * self.dt)
                if self.relaxed_solves == 1:
                    log.warning("QP (%s) infeasible at t = %.3f s: solved without the joint-range rows",
                                self.settings.solver, (self._tick - 1) * self.dt)
        self._solve_us.append((time.perf_counter() - start) * 1e6)
        if not solved:
            self.last_solved = False
            self.solve_failures += 1
            t = (self._tick - 1) * self.dt
            self.failure_times.append(t)
            if self.solve_failures == 1:
                log.warning("QP (%s) failed at t = %.3f s: eq. 8 torques used for that tick", self.settings.solver, t)
            self.solver.reset()
            self._zmp_predicted = None  # eq. 8's tick: no prediction to compare with
            self.spring_torques(q, qdot, self.tau_unsaturated, self.tau)  # eq. 8's, only now
            self.tau_fallback[:] = self.tau
            return self.tau
        self.last_solved = True  # q̈ and τ = M_eff·q̈ + offset written, saturated unless friction comes first
        if self._observer_gain > 0:
            self._predict_zmp()
        if friction is not None:  # as in eq. 8's tick (heavylift.core.control.friction)
            tau = self.tau_unsaturated
            tau += friction.torque(qdot, tau, robot, 0.5 * self.mass_estimate * GRAVITY)
            np.minimum(np.maximum(tau, self._torque_low, out=self.tau), robot.torque_limit, out=self.tau)
        return self.tau

    def _solve_relaxed(self) -> NDArray[np.float64] | None:
        """The tick's QP without its simple bounds on q̈ (the joint range and speed over the horizon),
        keeping the torque and ZMP rows: what keeps the robot up stays a constraint, the joint rows
        give way first (the joints' own stops still hold them) [rad/s²]; None if that too fails."""
        n = self._n
        lower, upper = self.lower.copy(), self.upper.copy()
        lower[:n], upper[:n] = NO_BOUND, -NO_BOUND
        self.solver.reset()
        try:
            return self.solver.solve(self.H, self.f, self.A, lower, upper)
        except Exception as err:  # a back-end error is a failed tick, not a crash of the loop
            log.debug("QP solver %s raised %s (relaxed)", self.settings.solver, err)
            return None

    def fallback_torques(self) -> NDArray[np.float64]:
        """Eq. 8's saturated torques for this tick [N·m] (into :attr:`tau_fallback`), which a
        failed solve uses; a solved tick does not compute them."""
        robot = self.robot
        return self.spring_torques(robot.q, robot.qdot, np.zeros(self._n), self.tau_fallback)

    def assemble(self, targets: HandTargets, epsilon: float) -> None:
        """Fill this tick's QP in place (after eq. 8's tick updated the model and the references).

        Cost ½q̈ᵀHq̈ + fᵀq̈ (:attr:`H`, :attr:`f`); constraints ``lower ≤ [q̈; A·q̈] ≤ upper`` with
        A = [M_eff; G_zmp]; the torques then are τ = M_eff·q̈ + :attr:`offset` [N·m], with M_eff
        (:attr:`mass_matrix`) M plus the held object's point masses [kg·m²].
        """
        s, robot, n = self.settings, self.robot, self._n
        q, qdot = robot.q, robot.qdot
        dyn = self.dynamics
        dyn.update(qdot)  # on the model's data, at the q its update just set
        J = self._jacobian  # the task stack's (eq. 8's tick filled it)
        if not self._jac_started:
            self._jac_prev[:] = J
            self._jac_started = True
        share = 1.0 if s.load_feedforward == "estimate" else epsilon
        par, flags = self._par, self._rows
        par[2] = 0.5 * share * self.mass_estimate * GRAVITY  # (ε·)g_obj, shared by the palms [N]
        par[3] = 0.5 * share * self.mass_estimate  # the fed-forward object as a point mass per palm [kg]
        load_each = par[4] = 0.5 * self.load_mass * GRAVITY  # what each palm carries, fed forward or not [N]
        soft = 1.0
        if self.planner is not None and self._tick <= self._soft_start_ticks:  # eq. 8's CoM soft start
            x = (self._tick - 1) / self._soft_start_ticks
            soft = x * x * (3.0 - 2.0 * x)
        par[5] = soft
        velocity = targets.velocity
        self.spring_scale = self._fill_qp(
            self._ws_data, self._ws_index, J, q, qdot, self._error, self._rate, dyn.mass_matrix, dyn.bias,
            robot.com, robot.palm_positions(), self.com_desired, velocity["left"], velocity["right"], self.posture)
        if self.grip is not None:  # grasp.squeeze: estimate: the grip rule's force in place of the springs'
            self._drive_grip(par[2])
        flags[3] = 1  # the targets' velocities are known from now on
        flags[4] = self.planner is not None  # and the CoM reference's (when there is one)
        load = self._load
        load[0] = load[1] = load_each
        self._zmp_force_z = robot.mass * GRAVITY + 2.0 * load_each
        self._zmp_load = load
        if self._observer_gain > 0:
            self._observe_zmp(load)
            upper = self.upper
            upper[2 * n:] -= self._zmp_force_z * (self.zmp.normals @ self.zmp_disturbance)

    def _drive_grip(self, lift_each: float) -> None:
        """Put the grip rule's squeeze (docs/grasp.md) into the tick's QP in place of the springs'.

        The kernel turned each pad's error beyond d_0 into a spring force f_i fed forward as J_iᵀ·f_i
        (inside the torque offset, the torque rows and the effort cost). Its squeeze s is the mean
        inward component f_i·n_i (n_i the pads' normals, facing the box; ``lift_each`` [N], the
        fed-forward weight on f_i,z, taken out first). As in eq. 8
        (:meth:`~heavylift.core.control.whole_body.WholeBodyController._grip_squeeze`), once the pads
        are blocked past d_0 (fully past 2·d_0) the rule's force N takes over: f_i += (N − s)·n_i,
        and Δτ = (N − s)·b, b = J_lᵀ·n_l + J_rᵀ·n_r, enters the offset, both torque rows and the
        effort cost's linear term (τ = M_eff·q̈ + offset). N is capped by what the arm joints can
        add to their static load (g(q) and half the estimated weight at each pad) within their
        limits (:func:`heavylift.core.control.grip.squeeze_capacity`). The ZMP rows do not change:
        a squeeze is internal to robot and box."""
        grip, robot, ws, n = self.grip, self.robot, self.workspace, self._n
        assert grip is not None
        normals = np.einsum("kij,kj->ki", robot.palm_rotations(), self._pad_normals)
        rows = self._pos_rows
        err = self._error  # eq. 8's task errors, before the kernel's dead band
        depth = 0.5 * float(err[rows[0]] @ normals[0] + err[rows[1]] @ normals[1])
        force = ws.force
        spring = 0.5 * sum(float(force[i] @ normals[i]) - lift_each * float(normals[i, 2]) for i in range(2))
        band = grip.settings.contact_band
        blend = min(max((depth - band) / band, 0.0), 1.0)
        demand = grip.update(self.mass_estimate, blend >= 1.0)
        jac = robot.jacobian
        unit = jac[rows[0]].T @ normals[0] + jac[rows[1]].T @ normals[1]
        share = 0.5 * max(self.mass_estimate, 0.0) * GRAVITY  # each pad's half of the estimated weight [N]
        static = robot.gravity + share * (jac[rows[0].start + 2] + jac[rows[1].start + 2])
        arms = self._arm_joints
        capacity = squeeze_capacity(static[arms], unit[arms], robot.torque_limit[arms], grip.settings.torque_headroom)
        applied = grip.apply(capacity)
        squeeze = (1.0 - blend) * spring + blend * applied
        self.squeeze[0], self.squeeze[1], self.squeeze[2] = demand, capacity, squeeze
        delta = squeeze - spring
        if delta == 0.0:
            return
        d_tau = delta * unit
        force += delta * normals
        ws.spring += d_tau
        ws.offset += d_tau
        self.upper[n:2 * n] -= d_tau
        self.lower[n:2 * n] -= d_tau
        if self._par[8] > 0:  # the torque cost: f += M_effᵀ·D·Δτ
            self.f += self.mass_matrix.T @ (ws.tau_w * d_tau)

    def _observe_zmp(self, load: NDArray[np.float64]) -> None:
        """Update the ZMP disturbance: measured (F/T) minus what last tick's q̈ predicted [m].

        The F/T sample of this tick answers last tick's torques; what the model misses there
        (contact forces unlike the assumed ones, L̇_c, the plate) shifts the polygon's edges.
        """
        wrench = getattr(self, "ft_wrench", None)
        robot = self.robot
        if self._observer_gain > 0 and wrench is not None and self._zmp_predicted is not None and wrench[2] > 0:
            measured = zmp_from_wrench(wrench[:3], wrench[3:], robot.base_height)
            if np.all(np.isfinite(measured)):
                raw = np.clip(measured - self._zmp_predicted, -self.settings.zmp_observer_limit,
                              self.settings.zmp_observer_limit)
                self.zmp_disturbance += self._observer_gain * (raw - self.zmp_disturbance)
        self._zmp_force_z = robot.mass * GRAVITY + float(load.sum())
        self._zmp_load = load

    def _predict_zmp(self) -> None:
        """The ZMP this tick's q̈ should give (compared with the next F/T sample) [m]."""
        robot = self.robot
        acc = robot.com_jacobian @ self.qddot + self.task_bias[self._com_rows]
        self._zmp_predicted = zmp_of_acceleration(robot.mass, robot.com, acc, robot.palm_positions(), self._zmp_load)
        self._zmp_force_z = robot.mass * (acc[2] + GRAVITY) + float(self._zmp_load.sum())

    # -- what the run reports -------------------------------------------------------------------
    def stats(self) -> dict[str, Any]:
        """The summary's QP keys: solver, failures, solve time median and p99 [µs]."""
        times = np.asarray(self._solve_us)
        return {
            "controller": self.kind,
            "qp_solver": self.settings.solver,
            "qp_solve_failures": self.solve_failures,
            "qp_failure_times_s": list(self.failure_times),
            "qp_relaxed_solves": self.relaxed_solves,
            "qp_solve_us": {"median": float(np.median(times)) if times.size else math.nan,
                            "p99": float(np.percentile(times, 99)) if times.size else math.nan},
        }
