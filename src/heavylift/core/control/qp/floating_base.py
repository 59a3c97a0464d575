"""The floating-base whole-body QP: a humanoid on its active legs, both soles in contact.

Decision variables, one tick: the generalized accelerations q̈ (the free base's 6 in MuJoCo's
layout: linear in the world [m/s²], angular in the base frame [rad/s²]; then every joint
[rad/s²]) and one 6-D wrench per sole, f_i = (force [N], moment about the sole's centre [N·m]) in
the world, what the floor exerts on the sole. With τ the joint torques [N·m], S the joint
selection, J_i the sole centre's 6-row Jacobian and f_h the external force at each hand,

    M(q)·q̈ + h(q, q̇) = Sᵀ·τ + Σ_i J_iᵀ·f_i + Σ_hands J_hᵀ·f_h                 (dynamics)
    J_i·q̈ + J̇_i·q̇ = 0                                                         (soles fixed)

h = MuJoCo's ``qfrc_bias`` less its passive forces (joint damping). The base's 6 rows of the
dynamics and the soles' rows are the QP's equalities (daqp's, never dropped); the joint rows give
τ, linear in the variables, bounded by the torque limits. Each sole's wrench, in its own frame,
keeps its normal force ≥ :attr:`FloatingBaseLimits.min_normal`, its tangential force inside the
friction pyramid |f_x|, |f_y| ≤ μ·f_z and its centre of pressure inside the sole rectangle
(|m_x| ≤ ½·l_y·f_z, |m_y| ≤ ½·l_x·f_z, each shrunk by ``cop_share``). Each joint's q̈ is bounded
so that q + q̇·h + ½·q̈·h² stays in its range over ``position_horizon`` h (a joint past a limit
is driven back). Joint-velocity limits are not here yet (the compiled model keeps no
URDF velocity).

Tasks, each a weighted least-squares term ‖J·q̈ + J̇·q̇ − a*‖² with a PD reference a* [m/s² or
rad/s²]: the CoM (x, y and z given), the pelvis orientation, each hand frame (position and
orientation), the joints' posture; a small regularisation of q̈ and of the wrenches spreads the
weight over both soles. The held load enters as f_h = (0, 0, −m̂·g/2) at each hand from a given
mass estimate m̂ [kg], never the true mass. J̇·q̇ is MuJoCo's (``mj_jacDot``) for the soles and
hands; for the CoM and the pelvis it is neglected (slow squats; it enters as a tracking error only).

These task rows are still built here (:meth:`FloatingBaseQp._cost`), not from the task objects of
:mod:`heavylift.core.tasks` that eq. 8 and the fixed-base QP loop over: those evaluate on the
controller's fixed-base :class:`~heavylift.core.model.RobotModel` (joint columns only, paper
order), while these need the floating model's nv columns (base 6 first) and its J̇·q̇, and their
pelvis error is quaternion-based (:meth:`FloatingBaseQp._rotation_error`), not the
:class:`~heavylift.core.tasks.orientation.OrientationTask`'s ½·Σ r_i × r_d,i. Consuming the task
list here needs the tasks evaluated on a floating model first (the legs issue).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.qp.solve import NO_BOUND, QpSolver
from heavylift.robots.build import BuiltRobot
from heavylift.robots.spec import SIDES, Side
from heavylift.core.constants import GRAVITY

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class FloatingBaseGains:
    """PD gains of the task references a* = kp·e + kd·ė [1/s², 1/s]."""

    com_kp: float = 100.0
    com_kd: float = 20.0
    pelvis_kp: float = 100.0
    pelvis_kd: float = 20.0
    hand_kp: float = 100.0
    hand_kd: float = 20.0
    posture_kp: float = 50.0
    posture_kd: float = 14.0


@dataclass(frozen=True)
class FloatingBaseWeights:
    """Each task's weight in the cost [-] (a weight per (m/s²)² or (rad/s²)²)."""

    com: float = 100.0
    pelvis: float = 10.0
    hands: float = 10.0
    posture: float = 0.1
    acceleration: float = 1e-4  #: on every q̈
    wrench: float = 1e-5  #: on every sole wrench component [per N² or (N·m)²]


@dataclass(frozen=True)
class FloatingBaseLimits:
    """Contact limits: friction μ [-], the least normal force [N], the share of the sole's half
    lengths the CoP may use [-]."""

    friction: float = 0.7
    min_normal: float = 10.0
    cop_share: float = 0.9
    #: joint position limits: q + q̇·h + ½·q̈·h² stays within the joint's range over this horizon h [s]
    position_horizon: float = 0.05


@dataclass
class FloatingBaseTargets:
    """What the tasks track: CoM [m] and its velocity [m/s] in the world, the pelvis orientation
    (w, x, y, z), the joints' posture [rad] (the build's joint order), optional hand frames
    (position [m], orientation (w, x, y, z)) and the held load's estimated mass [kg]."""

    com: Vector
    pelvis_quat: Vector
    posture: Vector
    com_velocity: Vector = field(default_factory=lambda: np.zeros(3))
    hands: Mapping[Side, tuple[Vector, Vector]] | None = None
    load_mass: float = 0.0


@dataclass(frozen=True)
class FloatingBaseSolution:
    """One tick's answer: q̈ (the model's dof order), the sole wrenches (n, 6) in the world [N, N·m]
    and the joint torques [N·m] in the build's joint order."""

    qacc: Vector
    wrenches: Vector
    tau: Vector


def full_mass_matrix(model: mujoco.MjModel, data: mujoco.MjData) -> Vector:
    """M(q) as a dense nv×nv matrix [kg, kg·m, kg·m²] (MuJoCo 4's ``mj_fullM(m, d, dst)``, 3.x's ``(m, dst, qM)``)."""
    out = np.zeros((model.nv, model.nv))
    if hasattr(data, "qM"):
        mujoco.mj_fullM(model, out, data.qM)
    else:
        mujoco.mj_fullM(model, data, out)
    return out


def floating_model(built: BuiltRobot, armature: float = 0.0) -> mujoco.MjModel:
    """The controller's model: the active-legs build with a free joint on its base, no floor.
    ``armature`` [kg·m²] goes to every joint that has none (as the plant gives it)."""
    mj = built.mjspec.copy()
    mj.body(built.spec.base).add_freejoint(name="hl_controller_base")
    for name in built.joint_names:
        joint = mj.joint(name)
        if not joint.armature:
            joint.armature = armature
    return mj.compile()


class FloatingBaseQp:
    """The QP of the module docstring for an active-legs build (``build_robot(spec, active_legs=True)``)."""

    def __init__(self, built: BuiltRobot, armature: float = 0.0, gains: FloatingBaseGains | None = None,
                 weights: FloatingBaseWeights | None = None, limits: FloatingBaseLimits | None = None) -> None:
        self.built = built
        self.model = floating_model(built, armature)
        self.data = mujoco.MjData(self.model)
        self.gains, self.weights = gains or FloatingBaseGains(), weights or FloatingBaseWeights()
        self.limits = limits or FloatingBaseLimits()
        m, obj = self.model, mujoco.mjtObj
        jids = [mujoco.mj_name2id(m, obj.mjOBJ_JOINT, n) for n in built.joint_names]
        self.qpos_adr = m.jnt_qposadr[jids].copy()
        self.dof_adr = m.jnt_dofadr[jids].copy()
        self.base_body = mujoco.mj_name2id(m, obj.mjOBJ_BODY, built.spec.base)
        self.soles = built.soles
        self.sole_bodies = [mujoco.mj_name2id(m, obj.mjOBJ_BODY, s.body) for s in built.soles]
        self.palm_sites = {s: mujoco.mj_name2id(m, obj.mjOBJ_SITE, mujoco.mj_id2name(
            built.model, obj.mjOBJ_SITE, built.palm_site[s])) for s in SIDES}
        self.nv, self.nj, self.nf = m.nv, built.dof, 6 * len(built.soles)
        self.nx = self.nv + self.nf
        self.rows = 6 + self.nf + self.nj + 9 * len(built.soles)
        self.solver = QpSolver("daqp", self.nx, self.rows, equalities=6 + self.nf)
        self.mass = float(m.body_subtreemass[self.base_body])

    # -- the state -------------------------------------------------------------------------
    def set_state(self, base_qpos: Vector, base_qvel: Vector, q: Vector, qdot: Vector) -> None:
        """The robot's state: the free base's qpos (7) and qvel (6), the joints' q [rad], q̇ [rad/s]."""
        d = self.data
        d.qpos[:7], d.qvel[:6] = base_qpos, base_qvel
        d.qpos[self.qpos_adr], d.qvel[self.dof_adr] = q, qdot
        mujoco.mj_forward(self.model, d)

    def sole_jacobians(self) -> tuple[list[Vector], list[Vector], list[Vector]]:
        """Per sole: its centre [m], its 6×nv Jacobian and J̇·q̇ (6) at the current state."""
        m, d = self.model, self.data
        points, jacs, drifts = [], [], []
        for sole, body in zip(self.soles, self.sole_bodies, strict=True):
            assert sole.pos is not None
            point = d.xpos[body] + d.xmat[body].reshape(3, 3) @ np.asarray(sole.pos)
            jac, dot = np.zeros((6, m.nv)), np.zeros((6, m.nv))
            mujoco.mj_jac(m, d, jac[:3], jac[3:], point, body)
            mujoco.mj_jacDot(m, d, dot[:3], dot[3:], point, body)
            points.append(point)
            jacs.append(jac)
            drifts.append(dot @ d.qvel)
        return points, jacs, drifts

    def hand_jacobian(self, side: Side) -> tuple[Vector, Vector]:
        """The palm site's 6×nv Jacobian (linear, angular; world) and J̇·q̇ (6)."""
        m, d = self.model, self.data
        site = self.palm_sites[side]
        body = int(m.site_bodyid[site])
        jac, dot = np.zeros((6, m.nv)), np.zeros((6, m.nv))
        mujoco.mj_jacSite(m, d, jac[:3], jac[3:], site)
        mujoco.mj_jacDot(m, d, dot[:3], dot[3:], d.site_xpos[site], body)
        return jac, dot @ d.qvel

    def bias(self, load_mass: float) -> Vector:
        """h with the load: qfrc_bias − qfrc_passive + Σ_hands J_hᵀ·(0, 0, m̂·g/2) [N, N·m]."""
        h = self.data.qfrc_bias - self.data.qfrc_passive
        if load_mass:
            for side in SIDES:
                jac, _ = self.hand_jacobian(side)
                h = h + jac[:3].T @ np.array([0.0, 0.0, load_mass * GRAVITY / 2])
        return np.asarray(h)

    # -- the problem -----------------------------------------------------------------------
    def _constraints(self, h: Vector, jacs: list[Vector], drifts: list[Vector]) -> tuple[Vector, Vector, Vector]:
        nv, nf, nx = self.nv, self.nf, self.nx
        mass_matrix = full_mass_matrix(self.model, self.data)
        jc = np.vstack(jacs)
        A = np.zeros((self.rows, nx))
        lower, upper = np.full(self.rows, NO_BOUND), np.zeros(self.rows)
        # base dynamics: M_b·q̈ − J_c,bᵀ·f = −h_b
        A[:6, :nv], A[:6, nv:] = mass_matrix[:6], -jc[:, :6].T
        lower[:6] = upper[:6] = -h[:6]
        # soles fixed: J_c·q̈ = −J̇_c·q̇
        A[6:6 + nf, :nv] = jc
        lower[6:6 + nf] = upper[6:6 + nf] = -np.concatenate(drifts)
        # torques: τ = M_j·q̈ + h_j − J_c,jᵀ·f within ±τ_max
        r = 6 + nf
        j = self.dof_adr
        A[r:r + self.nj, :nv], A[r:r + self.nj, nv:] = mass_matrix[j], -jc[:, j].T
        lower[r:r + self.nj] = -self.built.torque_limit - h[j]
        upper[r:r + self.nj] = self.built.torque_limit - h[j]
        r += self.nj
        for i, sole in enumerate(self.soles):
            rows = self._contact_rows(i, sole.size)
            A[r:r + 9, nv + 6 * i:nv + 6 * i + 6] = rows
            upper[r + 8] = -self.limits.min_normal
            r += 9
        self._mass_matrix = mass_matrix
        return A, lower, upper

    def _contact_rows(self, i: int, size: tuple[float, float] | None) -> Vector:
        """9 rows on sole i's wrench, each ≤ 0 (the last ≤ −min_normal): friction pyramid, CoP, normal."""
        assert size is not None
        rot = self.data.xmat[self.sole_bodies[i]].reshape(3, 3)  # sole frame → world
        ex, ey, ez = rot[:, 0], rot[:, 1], rot[:, 2]
        mu, hx, hy = self.limits.friction, self.limits.cop_share * size[0] / 2, self.limits.cop_share * size[1] / 2
        rows = np.zeros((9, 6))
        rows[0:2, :3] = np.outer([1.0, -1.0], ex) - mu * ez  # |f_x| ≤ μ·f_z
        rows[2:4, :3] = np.outer([1.0, -1.0], ey) - mu * ez  # |f_y| ≤ μ·f_z
        rows[4:6, :3], rows[4:6, 3:] = -hy * ez, np.outer([1.0, -1.0], ex)  # |m_x| ≤ h_y·f_z
        rows[6:8, :3], rows[6:8, 3:] = -hx * ez, np.outer([1.0, -1.0], ey)  # |m_y| ≤ h_x·f_z
        rows[8, :3] = -ez  # f_z ≥ min_normal
        return rows

    def _cost(self, targets: FloatingBaseTargets) -> tuple[Vector, Vector]:
        """H and g of Σ w·‖A·x − b‖² (q̈ part) plus the regularisation."""
        m, d, g, w = self.model, self.data, self.gains, self.weights
        nv = self.nv
        H = np.zeros((self.nx, self.nx))
        f = np.zeros(self.nx)

        def add(weight: float, jac: Vector, ref: Vector) -> None:
            H[:nv, :nv] += weight * jac.T @ jac
            f[:nv] -= weight * jac.T @ ref

        jcom = np.zeros((3, nv))
        mujoco.mj_jacSubtreeCom(m, d, jcom, self.base_body)
        com, vcom = d.subtree_com[self.base_body], jcom @ d.qvel
        add(w.com, jcom, g.com_kp * (targets.com - com) + g.com_kd * (targets.com_velocity - vcom))
        jrot = np.zeros((3, nv))
        mujoco.mj_jacBody(m, d, None, jrot, self.base_body)
        add(w.pelvis, jrot, g.pelvis_kp * self._rotation_error(targets.pelvis_quat, d.xquat[self.base_body])
            - g.pelvis_kd * (jrot @ d.qvel))
        if targets.hands is not None:
            for side, (pos, quat) in targets.hands.items():
                jac, drift = self.hand_jacobian(side)
                site = self.palm_sites[side]
                site_quat = np.zeros(4)
                mujoco.mju_mat2Quat(site_quat, d.site_xmat[site])
                err = np.concatenate([pos - d.site_xpos[site], self._rotation_error(quat, site_quat)])
                add(w.hands, jac, g.hand_kp * err - g.hand_kd * (jac @ d.qvel) - drift)
        # posture: the joints' own rows of q̈, a diagonal term
        j = self.dof_adr
        H[j, j] += w.posture
        f[j] -= w.posture * (g.posture_kp * (targets.posture - d.qpos[self.qpos_adr]) - g.posture_kd * d.qvel[j])
        H[:nv, :nv] += w.acceleration * np.eye(nv)
        H[nv:, nv:] += w.wrench * np.eye(self.nf)
        return 2.0 * H, 2.0 * f

    def _bounds(self) -> tuple[Vector, Vector]:
        """Simple bounds on x: the joints' q̈ from their position limits over the horizon [rad/s²]."""
        lo, hi = np.full(self.nx, NO_BOUND), np.full(self.nx, -NO_BOUND)
        h = self.limits.position_horizon
        q, qdot = self.data.qpos[self.qpos_adr], self.data.qvel[self.dof_adr]
        coast = q + qdot * h
        q_lo, q_hi = self.built.joint_range.T
        with np.errstate(invalid="ignore"):  # unlimited joints: ±inf ranges
            acc_lo = np.where(np.isfinite(q_lo), 2.0 * (q_lo - coast) / h**2, NO_BOUND)
            acc_hi = np.where(np.isfinite(q_hi), 2.0 * (q_hi - coast) / h**2, -NO_BOUND)
        lo[self.dof_adr] = acc_lo
        hi[self.dof_adr] = acc_hi  # acc_hi − acc_lo = 2·(q_hi − q_lo)/h² ≥ 0: never crossed
        return lo, hi

    @staticmethod
    def _rotation_error(target: Vector, current: Vector) -> Vector:
        """The rotation vector taking ``current`` to ``target``, in the world [rad]."""
        local = np.zeros(3)
        mujoco.mju_subQuat(local, np.asarray(target, dtype=float), np.asarray(current, dtype=float))
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, np.asarray(current, dtype=float))
        return np.asarray(rot.reshape(3, 3) @ local)

    def solve(self, targets: FloatingBaseTargets) -> FloatingBaseSolution | None:
        """One tick at the state of :meth:`set_state`; None if the QP has no solution."""
        h = self.bias(targets.load_mass)
        _, jacs, drifts = self.sole_jacobians()
        A, lower, upper = self._constraints(h, jacs, drifts)
        H, f = self._cost(targets)
        bounds_lo, bounds_hi = self._bounds()
        x = self.solver.solve(H, f, A, np.concatenate([bounds_lo, lower]), np.concatenate([bounds_hi, upper]))
        if x is None:
            self.solver.reset()
            return None
        qacc, wrench = x[:self.nv], x[self.nv:]
        j = self.dof_adr
        tau = self._mass_matrix[j] @ qacc + h[j] - np.vstack(jacs)[:, j].T @ wrench
        return FloatingBaseSolution(qacc, wrench.reshape(-1, 6), tau)
