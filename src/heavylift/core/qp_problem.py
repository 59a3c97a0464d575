"""The matrices of the QP whole-body controller (:mod:`heavylift.core.qp_controller`), one tick at a time.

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

GRAVITY = 9.81


class FixedBaseDynamics:
    """M(q) and h(q, q̇) of the controller's model in the paper's joint order, on its own MjData.

    A separate MjData keeps :class:`RobotModel`'s zero-velocity RNE (its gravity torques) intact.
    """

    def __init__(self, robot: RobotModel) -> None:
        self.model = robot.model
        self.data = mujoco.MjData(robot.model)
        self._qadr, self._dadr = robot._qadr, robot._dadr
        nv, n = robot.model.nv, len(robot._dadr)
        self._full = np.zeros((nv, nv))
        self._bias = np.zeros(nv)
        self._ix = np.ix_(self._dadr, self._dadr)
        #: Joint-space inertia M(q) [kg·m²], n×n.
        self.mass_matrix = np.zeros((n, n))
        #: Coriolis, centrifugal and gravity torques h(q, q̇) [N·m].
        self.bias = np.zeros(n)
        self._make_m = getattr(mujoco, "mj_makeM", None) or mujoco.mj_crb
        self._new_full_m = not hasattr(self.data, "qM")

    def update(self, q: NDArray[np.float64], qdot: NDArray[np.float64]) -> None:
        """Recompute M and h at ``q`` [rad], ``qdot`` [rad/s]."""
        m, d = self.model, self.data
        d.qpos[self._qadr] = q
        d.qvel[self._dadr] = qdot
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        self._make_m(m, d)
        mujoco.mj_comVel(m, d)
        mujoco.mj_rne(m, d, 0, self._bias)
        if self._new_full_m:
            mujoco.mj_fullM(m, d, self._full)
        else:  # MuJoCo 3.x: mj_fullM(m, dst, qM)
            mujoco.mj_fullM(m, self._full, d.qM)
        self.mass_matrix[:] = self._full[self._ix]
        self._bias.take(self._dadr, out=self.bias)


def support_polygon(radius: float, margin: float, sides: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """A regular polygon inscribed in the disk of radius ``radius − margin`` [m] about the origin.

    Returns the outward unit normals (sides×2) and offsets [m] of its edges: n_kᵀ·p ≤ r_k.
    Inscribed, so every point it admits lies inside the shrunk disk.
    """
    if sides < 3:
        raise ValueError(f"a support polygon needs >= 3 sides, got {sides}")
    reach = radius - margin
    if not reach > 0:
        raise ValueError(f"the ZMP margin ({margin} m) leaves no support region inside radius {radius} m")
    angle = (np.arange(sides) + 0.5) * 2.0 * math.pi / sides
    normals = np.column_stack([np.cos(angle), np.sin(angle)])
    return normals, np.full(sides, reach * math.cos(math.pi / sides))


def polygon_edges(vertices: NDArray[np.float64], margin: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The edges of a convex polygon (corners counter-clockwise, (N, 2) [m]) moved ``margin`` [m] in.

    Returns the outward unit normals (N×2) and offsets [m]: n_kᵀ·p ≤ n_kᵀ·v_k − margin, the
    region a ZMP keeps ``margin`` from every edge of (the soles' hull on feet).
    """
    v = np.asarray(vertices, dtype=float)
    edge = np.roll(v, -1, axis=0) - v
    normals = np.column_stack([edge[:, 1], -edge[:, 0]]) / np.linalg.norm(edge, axis=1)[:, None]
    offsets = np.einsum("ij,ij->i", normals, v) - margin
    if np.any(normals @ v.mean(axis=0) >= offsets):  # the corners' mean is no longer inside
        raise ValueError(f"the ZMP margin ({margin} m) leaves no support region inside the polygon")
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
        self._coef = np.zeros((k, 3))

    def rows(self, mass: float, com: NDArray[np.float64], com_jacobian: NDArray[np.float64],
             com_bias_acc: NDArray[np.float64], palms: NDArray[np.float64],
             palm_lift: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """G (k×n) and b (k) of the constraint at this state.

        Args:
            mass: robot mass m [kg]; com: robot CoM c [m]; com_jacobian: J_com (3×n);
            com_bias_acc: J̇_com·q̇ [m/s²]; palms: palm positions (2×3) [m];
            palm_lift: upward force each palm applies to the object, W_i [N] (2).
        """
        nx, ny, r = self.normals[:, 0], self.normals[:, 1], self.offsets
        cx, cy, cz = com
        coef = self._coef
        coef[:, 0] = -mass * cz * nx
        coef[:, 1] = -mass * cz * ny
        coef[:, 2] = mass * (nx * cx + ny * cy) - r * mass
        lift = float(palm_lift.sum())
        mx0 = mass * GRAVITY * cy + float(palm_lift @ palms[:, 1])  # M_x at a = 0
        my0 = mass * GRAVITY * cx + float(palm_lift @ palms[:, 0])  # −M_y at a = 0
        const = nx * my0 + ny * mx0 - r * (mass * GRAVITY + lift)
        return coef @ com_jacobian, -const - coef @ com_bias_acc


def zmp_of_acceleration(mass: float, com: NDArray[np.float64], com_acc: NDArray[np.float64],
                        palms: NDArray[np.float64], palm_lift: NDArray[np.float64]) -> NDArray[np.float64]:
    """The floor CoP (x, y) [m] :class:`ZmpRows` predicts for CoM acceleration ``com_acc`` [m/s²]."""
    cx, cy, cz = com
    ax, ay, az = com_acc
    fz = mass * (az + GRAVITY) + float(palm_lift.sum())
    mx = mass * (cy * az - cz * ay) + mass * GRAVITY * cy + float(palm_lift @ palms[:, 1])
    my = mass * (cz * ax - cx * az) - mass * GRAVITY * cx - float(palm_lift @ palms[:, 0])
    return np.array([-my / fz, mx / fz])


def joint_acceleration_bounds(q: NDArray[np.float64], qdot: NDArray[np.float64], joint_range: NDArray[np.float64],
                              velocity_limit: float, horizon: float,
                              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bounds on q̈ [rad/s²] that keep the joints in range and under the velocity limit.

    Position: q + q̇·T + ½·q̈·T² inside ``joint_range`` [rad] after the horizon T [s];
    velocity: |q̇ + q̈·T| ≤ ``velocity_limit`` [rad/s]. Where a joint already is past a bound,
    the tighter bound is relaxed so that the box is never empty (the joint is only asked to
    come back).
    """
    t = horizon
    low = np.maximum(2.0 * (joint_range[:, 0] - q - qdot * t) / (t * t), (-velocity_limit - qdot) / t)
    high = np.minimum(2.0 * (joint_range[:, 1] - q - qdot * t) / (t * t), (velocity_limit - qdot) / t)
    clash = low > high
    if clash.any():
        mid = 0.5 * (low + high)
        low = np.where(clash, mid, low)
        high = np.where(clash, mid, high)
    return low, high
