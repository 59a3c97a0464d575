"""Zero-moment point: from the CoM motion (eq. 5), from a measured wrench, and its margin.

Frames follow docs/design.md ("Frames and units"): world = robot base frame, origin on the floor at the centre of the
base plate, x forward, y left, z up. The support regions live in the floor plane (x, y).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import TypeGuard

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heavylift.core.checks import require_finite, require_positive
from heavylift.exceptions import ParameterError

__all__ = ["DiskSupport", "PolygonSupport", "SupportShape", "zmp_from_com", "zmp_from_wrench"]

FloatOrArray = float | NDArray[np.float64]


def zmp_from_com(
    x_com: FloatOrArray,
    z_com: FloatOrArray,
    xdd_com: FloatOrArray,
    z_zmp: float = 0.0,
    g: float = 9.81,
) -> FloatOrArray:
    """ZMP x of the cart-table model (eq. 5): x_zmp = x_com − (z_com − z_zmp)/g · ẍ_com.

    Args:
        x_com: CoM x [m].
        z_com: CoM height [m].
        xdd_com: CoM x acceleration [m/s²].
        z_zmp: Height of the plane the ZMP lies in [m] (the floor: 0).
        g: Gravity acceleration [m/s²]; > 0.

    Returns:
        x_zmp [m]; a float for float inputs, else an array broadcast from the inputs.
        (The same formula gives y_zmp from y_com and ÿ_com.)
    """
    if not g > 0.0:
        raise ParameterError(f"g must be > 0, got {g}")
    if isinstance(x_com, (float, int)) and isinstance(z_com, (float, int)) and isinstance(
        xdd_com, (float, int)
    ):
        return x_com - (z_com - z_zmp) / g * xdd_com
    x = np.asarray(x_com, dtype=float)
    z = np.asarray(z_com, dtype=float)
    xdd = np.asarray(xdd_com, dtype=float)
    return x - (z - z_zmp) / g * xdd


def zmp_from_wrench(
    force: ArrayLike, torque: ArrayLike, sensor_height: float
) -> NDArray[np.float64]:
    """Floor ZMP (x, y) [m] from the wrench a force plate exerts on the robot.

    Input: the force F [N] and the moment M [N·m] that the plate exerts ON the robot, taken
    about the sensor origin S = (0, 0, h), in world-aligned axes.

    Derivation: carry the wrench to a floor point P = (p_x, p_y, 0); its moment there is
    M_P = M + (S − P) × F, with S − P = (−p_x, −p_y, h):

        M_P,x = M_x − p_y·F_z − h·F_y
        M_P,y = M_y + p_x·F_z + h·F_x

    The ZMP is the floor point where both horizontal moments vanish:

        p_x = −(M_y + h·F_x) / F_z,    p_y = (M_x − h·F_y) / F_z,

    which reduces to the familiar p_x = −M_y/F_z, p_y = M_x/F_z at h = 0. A robot pushed
    forward by the plate (F_x > 0, i.e. accelerating forward) has its ZMP behind the point
    below its CoM, as eq. 5 says.

    Args:
        force: F [N], shape (..., 3).
        torque: M [N·m] about S, shape (..., 3).
        sensor_height: h [m], height of the sensor origin above the floor; finite.

    Returns:
        (p_x, p_y) [m], shape (..., 2). Where F_z <= 0 (nothing presses on the plate, so no ZMP
        exists) both are NaN.
    """
    require_finite("sensor_height", sensor_height)
    f = np.asarray(force, dtype=float)
    m = np.asarray(torque, dtype=float)
    if f.shape[-1:] != (3,) or m.shape[-1:] != (3,):
        raise ParameterError(
            f"force and torque must have shape (..., 3), got {f.shape} and {m.shape}"
        )
    h = sensor_height
    if f.ndim == 1 and m.ndim == 1:
        # One wrench per control tick: plain floats, no temporaries, no errstate.
        fx, fy, fz = float(f[0]), float(f[1]), float(f[2])
        if not fz > 0.0:
            return np.array([math.nan, math.nan])
        return np.array([-(float(m[1]) + h * fx) / fz, (float(m[0]) - h * fy) / fz])
    fz_all = f[..., 2]
    loaded = fz_all > 0.0
    safe_fz = np.where(loaded, fz_all, 1.0)
    p_x = np.where(loaded, -(m[..., 1] + h * f[..., 0]) / safe_fz, np.nan)
    p_y = np.where(loaded, (m[..., 0] - h * f[..., 1]) / safe_fz, np.nan)
    return np.stack(np.broadcast_arrays(p_x, p_y), axis=-1)


def _as_points(point: ArrayLike) -> NDArray[np.float64]:
    p = np.asarray(point, dtype=float)
    if p.shape[-1:] != (2,):
        raise ParameterError(f"point must have shape (..., 2), got {p.shape}")
    return p


def _is_single_point(point: ArrayLike) -> TypeGuard[tuple[float, float] | list[float]]:
    return (
        isinstance(point, (tuple, list))
        and len(point) == 2
        and isinstance(point[0], (float, int))
        and isinstance(point[1], (float, int))
    )


class DiskSupport:
    """A circular support region in the floor plane (the paper's round base plate).

    Args:
        radius: Radius [m]; > 0.
        center: Centre (x, y) [m].
    """

    __slots__ = ("_radius", "_center")

    def __init__(self, radius: float, center: Sequence[float] = (0.0, 0.0)) -> None:
        require_positive("radius", radius)
        if len(center) != 2 or not all(math.isfinite(c) for c in center):
            raise ParameterError(f"center must be two finite numbers, got {center}")
        self._radius = float(radius)
        self._center = (float(center[0]), float(center[1]))

    @property
    def radius(self) -> float:
        """Radius [m]."""
        return self._radius

    @property
    def center(self) -> tuple[float, float]:
        """Centre (x, y) [m]."""
        return self._center

    @property
    def front_x(self) -> float:
        """Largest x of the disk, its front edge [m]: the planners' default u_x (docs/design.md, "The support")."""
        return self._center[0] + self._radius

    def describe(self) -> str:
        """The region in words, for a message."""
        return f"the {self._radius:g} m plate"

    def margin(self, point: ArrayLike) -> FloatOrArray:
        """Signed distance [m] from ``point`` (x, y) [m] to the rim: > 0 inside, < 0 outside.

        ``point`` has shape (..., 2); the result has shape (...) (a float for one point).
        """
        cx, cy = self._center
        if _is_single_point(point):
            return self._radius - math.hypot(point[0] - cx, point[1] - cy)
        p = _as_points(point)
        distance = np.hypot(p[..., 0] - cx, p[..., 1] - cy)
        result = self._radius - distance
        return float(result) if result.ndim == 0 else result

    def contains(self, point: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``point`` (x, y) [m] lies inside or on the rim; shape as :meth:`margin`."""
        inside = np.asarray(self.margin(point)) >= 0.0
        return bool(inside) if inside.ndim == 0 else inside

    def __repr__(self) -> str:
        return f"DiskSupport(radius={self._radius}, center={self._center})"


class PolygonSupport:
    """A convex polygonal support region in the floor plane.

    Args:
        vertices: Corners (x, y) [m], shape (N, 2), N >= 3, in either orientation (stored
            counter-clockwise). The polygon must be convex, simple and of non-zero area;
            collinear intermediate vertices are allowed.
    """

    __slots__ = ("_vertices", "_edge", "_edge_length", "_inward_normal")

    def __init__(self, vertices: ArrayLike) -> None:
        v = np.array(vertices, dtype=float)
        if v.ndim != 2 or v.shape[1] != 2:
            raise ParameterError(f"vertices must have shape (N, 2), got {v.shape}")
        if v.shape[0] < 3:
            raise ParameterError(f"vertices must hold at least 3 points, got {v.shape[0]}")
        if not np.all(np.isfinite(v)):
            raise ParameterError("vertices must be finite")
        edge = np.roll(v, -1, axis=0) - v
        edge_length = np.hypot(edge[:, 0], edge[:, 1])
        scale = float(np.max(edge_length))
        if np.any(edge_length <= 1e-12 * scale):
            raise ParameterError("vertices must not repeat (an edge has zero length)")
        signed_area = 0.5 * float(np.sum(v[:, 0] * edge[:, 1] - v[:, 1] * edge[:, 0]))
        if abs(signed_area) <= 1e-12 * scale**2:
            raise ParameterError(f"vertices enclose no area (signed area {signed_area})")
        if signed_area < 0.0:
            v = v[::-1].copy()
            edge = np.roll(v, -1, axis=0) - v
            edge_length = np.hypot(edge[:, 0], edge[:, 1])
        next_edge = np.roll(edge, -1, axis=0)
        turn_cross = edge[:, 0] * next_edge[:, 1] - edge[:, 1] * next_edge[:, 0]
        turn_dot = np.sum(edge * next_edge, axis=1)
        turn_angle = np.arctan2(turn_cross, turn_dot)
        # Left turns only rules out reflex corners; a total turn of exactly 2π also rules out
        # self-intersecting stars such as the pentagram, which turn left all the way round.
        if np.any(turn_angle < -1e-9) or not math.isclose(
            float(np.sum(turn_angle)), 2.0 * math.pi, abs_tol=1e-6
        ):
            raise ParameterError("vertices must form a convex, non-self-intersecting polygon")
        self._vertices = v
        self._edge = edge
        self._edge_length = edge_length
        # Counter-clockwise: the interior is on the left of each edge.
        self._inward_normal = np.stack([-edge[:, 1], edge[:, 0]], axis=1) / edge_length[:, None]

    @property
    def vertices(self) -> NDArray[np.float64]:
        """Corners (x, y) [m], shape (N, 2), counter-clockwise (a copy)."""
        return self._vertices.copy()

    @property
    def front_x(self) -> float:
        """Largest x of the polygon, its front edge [m]: the planners' default u_x (docs/design.md, "The support")."""
        return float(np.max(self._vertices[:, 0]))

    def describe(self) -> str:
        """The region in words, for a message."""
        lo, hi = self._vertices.min(axis=0), self._vertices.max(axis=0)
        return (f"the support polygon (x {lo[0]:+.3f} to {hi[0]:+.3f} m, "
                f"y {lo[1]:+.3f} to {hi[1]:+.3f} m)")

    def margin(self, point: ArrayLike) -> FloatOrArray:
        """Signed distance [m] from ``point`` (x, y) [m] to the boundary: > 0 inside, < 0 outside.

        Inside a convex polygon the nearest boundary point lies on the nearest edge line;
        outside it may be a corner, so the distance is taken to the edge *segments*.
        ``point`` has shape (..., 2); the result has shape (...) (a float for one point).
        """
        p = _as_points(point)
        rel = p[..., None, :] - self._vertices  # from each edge's start, shape (..., N, 2)
        height = np.sum(rel * self._inward_normal, axis=-1)  # signed distance to each line
        along = np.sum(rel * self._edge, axis=-1) / self._edge_length**2
        closest = self._edge * np.clip(along, 0.0, 1.0)[..., None]
        to_segment = np.hypot(rel[..., 0] - closest[..., 0], rel[..., 1] - closest[..., 1])
        inside = np.all(height >= 0.0, axis=-1)
        result = np.where(inside, np.min(height, axis=-1), -np.min(to_segment, axis=-1))
        return float(result) if result.ndim == 0 else result

    def contains(self, point: ArrayLike) -> bool | NDArray[np.bool_]:
        """Whether ``point`` (x, y) [m] lies inside or on the boundary; shape as :meth:`margin`."""
        inside = np.asarray(self.margin(point)) >= 0.0
        return bool(inside) if inside.ndim == 0 else inside

    def __repr__(self) -> str:
        return f"PolygonSupport(vertices={self._vertices.tolist()})"


#: A support region in the floor plane: the plate's disk or the soles' convex hull.
SupportShape = DiskSupport | PolygonSupport
