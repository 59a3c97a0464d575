"""The matrices of the QP whole-body controller (:mod:`heavylift.core.control.qp.controller`), one tick at a time.

Decision variable: the joint accelerations q̈ [rad/s²] of the controller's fixed-base model.
Torques are eliminated through its inverse dynamics,

    τ = M(q)·q̈ + h(q, q̇) + Σ_palms J_pᵀ·f_p                                   [N·m]

with h = C(q, q̇)·q̇ + g(q) (MuJoCo's RNE with zero acceleration) and f_p [N, N·m] the wrench each
palm applies to what it holds (the fed-forward share of the estimated weight, as eq. 8's ε·g_obj,
plus the squeeze): the held object pushes back with −f_p, so adding J_pᵀ·f_p keeps q̈ as planned.

The ZMP constraint is linear in q̈ through the robot's linear momentum rate m·c̈ = m·(J_com·q̈ +
J̇_com·q̇); the rate of the angular momentum about the CoM, L̇_c, is neglected (the arms move
slowly next to the trunk; the margin of :class:`ZmpRows` covers it). The squeeze forces of the
two palms are equal and opposite along the palm-to-palm line, so they drop out of the base
wrench; only the fed-forward weight enters it. Nothing here is robot-specific: sizes come from
the :class:`~heavylift.core.model.RobotModel`.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.model import RobotModel
from heavylift.robots.support import SupportRegion
from heavylift.core.constants import GRAVITY



class FixedBaseDynamics:
    """M(q) and h(q, q̇) of the controller's model in the paper's joint order.

    :meth:`update` works on the model's own MjData right after :meth:`RobotModel.update
    <heavylift.core.model.RobotModel.update>` (which ran ``mj_kinematics`` and ``mj_comPos`` at
    this q): one forward-position pass a tick serves eq. 8, the load estimator and the QP. Only the
    velocity terms are added (``mj_comVel``, ``mj_rne``), and that data's ``qvel``, ``cvel`` and
    ``cdof_dot`` are put back to zero afterwards, so its ``mj_rne`` keeps giving pure gravity torques.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.model = robot.model
        self.robot = robot
        d = robot.data
        self._qvel, self._cvel, self._cdof_dot = d.qvel, d.cvel, d.cdof_dot
        self._qadr, self._dadr = robot._qadr, robot._dadr
        nv, n = robot.model.nv, len(robot._dadr)
        self._full = np.zeros((nv, nv))
        self._bias = np.zeros(nv)
        #: M's entries in the paper's joint order, as flat indices into the nv×nv matrix
        self._flat = (self._dadr[:, None] * nv + self._dadr[None, :]).astype(np.intp)
        #: Joint-space inertia M(q) [kg·m²], n×n.
        self.mass_matrix = np.zeros((n, n))
        #: Coriolis, centrifugal and gravity torques h(q, q̇) [N·m].
        self.bias = np.zeros(n)
        self._make_m = getattr(mujoco, "mj_makeM", None) or mujoco.mj_crb
        self._new_full_m = not hasattr(d, "qM")

    def update(self, qdot: NDArray[np.float64]) -> None:
        """Recompute M and h at the model's current q (its last ``update``) and ``qdot`` [rad/s]."""
        m, d = self.model, self.robot.data
        self._make_m(m, d)  # composite rigid bodies: cinert and cdof from mj_comPos
        self._qvel.put(self._dadr, qdot)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        self._qvel.fill(0.0)
        self._cvel.fill(0.0)
        self._cdof_dot.fill(0.0)
        if self._new_full_m:
            mujoco.mj_fullM(m, d, self._full)
        else:  # MuJoCo 3.x: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(m, self._full, d.qM)
        self._full.take(self._flat, out=self.mass_matrix)
        self._bias.take(self._dadr, out=self.bias)


def support_halfspaces(region: SupportRegion, margin: float, sides: int,
                       ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The support region shrunk by ``margin`` [m] as half-planes n_kᵀ·p ≤ r_k (floor xy, base frame).

    A convex polygon (``region.polygon``, counter-clockwise corners, e.g. the hull of the soles):
    each edge's outward unit normal, its offset moved in by the margin, so every admitted point
    is at least ``margin`` from every edge. A disk (``region.radius``, the plate): the regular
    ``sides``-gon inscribed in the disk of radius r − margin about the origin, so every admitted
    point lies inside the shrunk disk. Returns the normals (k×2) and offsets (k) [m].

    Raises:
        ValueError: fewer than 3 sides, or nothing left after the shrink (a polygon: its centroid
            no longer inside, a disk: r ≤ margin).
    """
    if region.polygon is None:
        if sides < 3:
            raise ValueError(f"a support polygon needs >= 3 sides, got {sides}")
        assert region.radius is not None
        reach = region.radius - margin
        if not reach > 0:
            raise ValueError(f"the ZMP margin ({margin} m) leaves no support region inside radius {region.radius} m")
        angle = (np.arange(sides) + 0.5) * 2.0 * math.pi / sides
        normals = np.column_stack([np.cos(angle), np.sin(angle)])
        return normals, np.full(sides, reach * math.cos(math.pi / sides))
    corners = np.asarray(region.polygon, dtype=float)
    if len(corners) < 3:
        raise ValueError(f"a support polygon needs >= 3 corners, got {len(corners)}")
    edges = np.roll(corners, -1, axis=0) - corners
    normals = np.column_stack([edges[:, 1], -edges[:, 0]]) / np.linalg.norm(edges, axis=1)[:, None]
    offsets = np.einsum("ij,ij->i", normals, corners) - margin
    centroid = corners.mean(axis=0)
    if not np.all(normals @ centroid < offsets):
        raise ValueError(f"the ZMP margin ({margin} m) leaves no support region inside the support polygon")
    return normals, offsets


class ZmpRows:
    """The ZMP-in-polygon constraint as rows G·q̈ ≤ b (the base wrench's floor CoP, z = 0).

    With a = c̈ the robot CoM acceleration [m/s²], m the robot mass [kg], W_i the upward force the
    palms put on the object at p_i [N] (fed-forward weight), the base wrench on the robot is

        F_z = m·(a_z + g) + ΣW_i,   M_x = m·(c_y·a_z − c_z·a_y) + m·g·c_y + ΣW_i·p_iy,
        M_y = m·(c_z·a_x − c_x·a_z) − m·g·c_x − ΣW_i·p_ix               (about the floor origin)

    and its CoP is p = (−M_y, M_x)/F_z. For an edge n_kᵀ·p ≤ r_k (F_z > 0): n_x·(−M_y) +
    n_y·M_x − r_k·F_z ≤ 0, linear in a, and a = J_com·q̈ + J̇_com·q̇.
    """

    def __init__(self, normals: NDArray[np.float64], offsets: NDArray[np.float64]) -> None:
        self.normals = normals
        self.offsets = offsets
        k = len(offsets)
        #: rows n_x, n_y, r (3×k)
        self.nnr = np.vstack([normals.T, offsets])
        self._nnr = self.nnr
        self._vec = np.zeros(3)
        self._coef = np.zeros((3, k))
        self._tmp = np.zeros(k)

    def rows(self, mass: float, com: NDArray[np.float64], com_jacobian: NDArray[np.float64],
             com_bias_acc: NDArray[np.float64], palms: NDArray[np.float64],
             palm_lift: NDArray[np.float64], out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
             ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """G (k×n) and b (k) of the constraint at this state (written into ``out`` if given).

        Args:
            mass: robot mass m [kg]; com: robot CoM c [m]; com_jacobian: J_com (3×n);
            com_bias_acc: J̇_com·q̇ [m/s²]; palms: palm positions (2×3) [m];
            palm_lift: upward force each palm applies to the object, W_i [N] (2).
            out: preallocated (k×n, k) arrays (C-contiguous), or None for new ones.
        """
        cx, cy, cz = float(com[0]), float(com[1]), float(com[2])
        coef = self._coef  # transposed, 3×k: rows m·[−c_z·n_x, −c_z·n_y, n_x·c_x + n_y·c_y − r]
        np.multiply(self._nnr[:2], -mass * cz, out=coef[:2])
        v = self._vec
        v[0], v[1], v[2] = mass * cx, mass * cy, -mass
        np.dot(v, self._nnr, out=coef[2])
        w_l, w_r = float(palm_lift[0]), float(palm_lift[1])
        v[0] = -(mass * GRAVITY * cx + w_l * float(palms[0, 0]) + w_r * float(palms[1, 0]))  # −(−M_y at a = 0)
        v[1] = -(mass * GRAVITY * cy + w_l * float(palms[0, 1]) + w_r * float(palms[1, 1]))  # −(M_x at a = 0)
        v[2] = mass * GRAVITY + w_l + w_r  # F_z at a = 0
        G, b = out if out is not None else (np.empty((len(self.offsets), com_jacobian.shape[1])),
                                            np.empty(len(self.offsets)))
        np.dot(coef.T, com_jacobian, out=G)
        # b = −(n_x·(−M_y0) + n_y·M_x0 − r·F_z0) − coef·J̇_com·q̇
        np.dot(v, self._nnr, out=b)
        b -= np.dot(com_bias_acc, coef, out=self._tmp)
        return G, b


def zmp_of_acceleration(mass: float, com: NDArray[np.float64], com_acc: NDArray[np.float64],
                        palms: NDArray[np.float64], palm_lift: NDArray[np.float64]) -> NDArray[np.float64]:
    """The floor CoP (x, y) [m] :class:`ZmpRows` predicts for CoM acceleration ``com_acc`` [m/s²]."""
    cx, cy, cz = com
    ax, ay, az = com_acc
    fz = mass * (az + GRAVITY) + float(palm_lift.sum())
    mx = mass * (cy * az - cz * ay) + mass * GRAVITY * cy + float(palm_lift @ palms[:, 1])
    my = mass * (cz * ax - cx * az) - mass * GRAVITY * cx - float(palm_lift @ palms[:, 0])
    return np.array([-my / fz, mx / fz])


def spring_scale(base: NDArray[np.float64], spring: NDArray[np.float64], limit: NDArray[np.float64],
                 scratch: NDArray[np.float64]) -> float:
    """The largest α in [0, 1] with |base + α·spring| ≤ limit joint by joint (0 if none) [-].

    The palm springs (squeeze, load not yet fed forward) [N·m] get what the joints can give after
    gravity and the fed-forward weight (``base`` [N·m]), so q̈ never has to absorb a torque excess.
    ``scratch``: an array of the joints' size to work in.
    """
    total = np.add(base, spring, out=scratch)
    np.abs(total, out=total)
    if np.all(total <= limit):  # the whole spring fits: α = 1 (the common case, 4 calls)
        return 1.0
    sign = np.sign(spring)
    push = sign * spring  # |spring|
    over = push > 1e-12
    if not over.any():
        return 1.0
    room = limit - sign * base
    return max(0.0, min(1.0, float(np.min(room[over] / push[over]))))


def braking_limit(distance: NDArray[np.float64], speed: NDArray[np.float64], deceleration: float, dt: float,
                  horizon: float) -> NDArray[np.float64]:
    """The largest q̈ toward a joint stop [rad/s²] that keeps the joint able to stop before it.

    Viability (Del Prete, RA-L 2018, "Joint position and velocity bounds in discrete-time
    acceleration/torque control of robot manipulators"): with x the distance to the stop [rad]
    and v the speed toward it [rad/s] (both per joint, may be negative), after one tick dt [s] at
    q̈ = a the joint must still be able to stop within the remaining distance at the deceleration
    D [rad/s²]:  (v + a·dt)² ≤ 2·D·(x − v·dt − ½·a·dt²)  whenever v + a·dt ≥ 0.  The largest such
    a is the upper root of dt²·a² + dt·(2v + D·dt)·a + v² + 2D·dt·v − 2D·x = 0 (written in the
    cancellation-free form −2c/(b + √Δ)), or −v/dt (stopped within the tick) when that is larger
    or no root exists (Δ = D·dt²·(D·dt² − 4·v·dt + 8x) < 0: at the stop, still moving toward it).

    Two guards for a plant that does not follow the model's q̈ exactly: outside the viable set
    the demand is capped at −D − (v − √(2D·x⁺))/T (the excess over the viable speed shed over the
    horizon T [s] on top of D, rather than within one tick: a jolt is what this bound is for
    avoiding); a joint past its stop (x < 0) is brought back at most as the horizon rule does,
    a ≤ 2(x − v·T)/T².
    """
    d = deceleration
    x, v = np.asarray(distance, dtype=float), np.asarray(speed, dtype=float)
    b = dt * (2.0 * v + d * dt)
    c = v * v + 2.0 * d * dt * v - 2.0 * d * x
    disc = d * dt * dt * (d * dt * dt - 4.0 * v * dt + 8.0 * x)
    root = np.full(len(x), -np.inf)
    real = disc >= 0.0
    s = np.sqrt(np.where(real, disc, 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        stable = np.where(b > 0.0, -2.0 * c / (b + s), (-b + s) / (2.0 * dt * dt))
    root[real] = stable[real]
    limit = np.maximum(root, -v / dt)
    excess = v - np.sqrt(2.0 * d * np.maximum(x, 0.0))
    limit = np.maximum(limit, -d - excess / horizon)
    past = x < 0.0
    limit[past] = np.minimum(limit[past], 2.0 * (x[past] - v[past] * horizon) / (horizon * horizon))
    limit[np.isposinf(x)] = np.inf  # an unlimited joint
    return limit


def joint_acceleration_bounds(q: NDArray[np.float64], qdot: NDArray[np.float64], joint_range: NDArray[np.float64],
                              velocity_limit: float, horizon: float, deceleration: float = 0.0, dt: float = 0.001,
                              out: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
                              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds on q̈ [rad/s²] that keep the joints in range and under the velocity limit.

    Position, with ``deceleration`` 0 (the horizon rule): q + q̇·T + ½·q̈·T² inside
    ``joint_range`` [rad] after the horizon T [s]. It lets a joint arrive at its stop with speed
    (near a stop the bound is a spring-damper of natural frequency √2/T, damping ratio 1/√2:
    it overshoots) and then brakes it at ≈ 2·q̇/T. With ``deceleration`` D > 0 [rad/s²] (the
    braking rule): :func:`braking_limit` toward each stop with the control period ``dt`` [s], a
    joint slows down in time to stop at the range at D at most. Velocity, either way:
    |q̇ + q̈·T| ≤ ``velocity_limit`` [rad/s]; with the braking rule the range wins where the two
    clash (a joint braking for its stop harder than the speed rule's (v_max + q̇)/T). Where a
    joint already is past a bound, the tighter bound is relaxed so that the box is never empty
    (the joint is only asked to come back).
    ``out``: preallocated (low, high) to write into.
    """
    t = horizon
    low, high = out if out is not None else (np.empty(len(q)), np.empty(len(q)))
    if deceleration > 0.0:  # the range rule wins over the speed rule where they clash
        rng_high = braking_limit(joint_range[:, 1] - q, qdot, deceleration, dt, t)
        rng_low = -braking_limit(q - joint_range[:, 0], -qdot, deceleration, dt, t)
        np.minimum(np.maximum(rng_low, (-velocity_limit - qdot) / t), rng_high, out=low)
        np.maximum(np.minimum(rng_high, (velocity_limit - qdot) / t), rng_low, out=high)
    else:
        drift = q + qdot * t
        k = 2.0 / (t * t)
        np.subtract(joint_range[:, 0], drift, out=low)
        low *= k
        np.subtract(joint_range[:, 1], drift, out=high)
        high *= k
        np.maximum(low, (-velocity_limit - qdot) / t, out=low)
        np.minimum(high, (velocity_limit - qdot) / t, out=high)
    clash = low > high
    if clash.any():
        mid = 0.5 * (low + high)
        low[clash] = mid[clash]
        high[clash] = mid[clash]
    return low, high
