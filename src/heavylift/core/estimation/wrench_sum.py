"""Several 6-axis F/T sensors as one: each wrench carried to a common frame and summed.

A robot on its own feet carries one F/T sensor per ankle (docs/design.md, "The support",
``support.kind: feet``). The mass estimate (Sec. 3.2) needs the total vertical force the floor
holds the robot up with, and the ZMP (the point of eq. 5 on the floor) the moment of the total
wrench about the floor. Each sensor reports the wrench (f_i, m_i) exerted ON the robot above it,
in its own frame, about its own origin. With R_i its orientation and p_i its origin in the
common frame (the base frame: legs locked, so both are fixed and known from the kinematics),
the total wrench about a point c is

    F = Σ R_i f_i,        M_c = Σ [R_i m_i + (p_i − c) × R_i f_i]      (rigid-body statics).

Carried about the base origin, it is what a single sensor under the base would read, so the
plate's formulas apply unchanged (:func:`heavylift.core.estimation.zmp.zmp_from_wrench` with the base's
height above the floor; the mass estimate from its F_z). The floor ZMP of N wrenches is
:func:`zmp_from_wrenches`.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from heavylift.core.estimation.zmp import zmp_from_wrench
from heavylift.exceptions import ParameterError

__all__ = ["FtArray", "sum_wrenches", "zmp_from_wrenches"]


def _frames(wrenches: ArrayLike, rotations: ArrayLike,
            positions: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    w = np.asarray(wrenches, dtype=float)
    r = np.asarray(rotations, dtype=float)
    p = np.asarray(positions, dtype=float)
    n = w.shape[0] if w.ndim == 2 else -1
    if w.ndim != 2 or w.shape[1] != 6 or r.shape != (n, 3, 3) or p.shape != (n, 3) or n < 1:
        raise ParameterError(f"wrenches (N, 6), rotations (N, 3, 3) and positions (N, 3) must agree, "
                             f"got {w.shape}, {r.shape} and {p.shape}")
    return w, r, p


def sum_wrenches(wrenches: ArrayLike, rotations: ArrayLike, positions: ArrayLike,
                 point: ArrayLike = (0.0, 0.0, 0.0)) -> NDArray[np.float64]:
    """Total wrench of N sensors in the common frame, about ``point``.

    Args:
        wrenches: (f_i [N], m_i [N·m]) per sensor, shape (N, 6): the wrench exerted on the
            robot, in the sensor's frame, about the sensor's origin.
        rotations: R_i, shape (N, 3, 3): sensor frame to common frame.
        positions: p_i [m], shape (N, 3): the sensor origins in the common frame.
        point: c [m], the point the total moment is taken about, in the common frame.

    Returns:
        (F [N], M_c [N·m]) in the common frame, shape (6,).
    """
    w, r, p = _frames(wrenches, rotations, positions)
    c = np.asarray(point, dtype=float)
    if c.shape != (3,):
        raise ParameterError(f"point must have shape (3,), got {c.shape}")
    f = np.einsum("nij,nj->ni", r, w[:, :3])
    m = np.einsum("nij,nj->ni", r, w[:, 3:]) + np.cross(p - c, f)
    return np.concatenate([f.sum(axis=0), m.sum(axis=0)])


def zmp_from_wrenches(wrenches: ArrayLike, rotations: ArrayLike, positions: ArrayLike,
                      floor_z: float) -> NDArray[np.float64]:
    """Floor ZMP (x, y) [m] of N sensor wrenches (:func:`sum_wrenches`), in the common frame.

    The total wrench is taken about the floor point (0, 0, ``floor_z``) and its ZMP is where the
    horizontal moment vanishes, p_x = −M_y/F_z, p_y = M_x/F_z (NaN where F_z <= 0).

    Args:
        wrenches: the sensors' wrenches, as :func:`sum_wrenches`.
        rotations: R_i, as :func:`sum_wrenches`.
        positions: p_i [m], as :func:`sum_wrenches`.
        floor_z: height of the floor in the common frame [m].
    """
    total = sum_wrenches(wrenches, rotations, positions, (0.0, 0.0, floor_z))
    return zmp_from_wrench(total[:3], total[3:], 0.0)


class FtArray:
    """Fixed F/T sensors on one robot, combined into a virtual sensor at the common frame's origin.

    Args:
        rotations: R_i, shape (N, 3, 3), sensor frame to common (base) frame.
        positions: p_i [m], shape (N, 3), sensor origins in the common frame.
    """

    __slots__ = ("rotations", "positions", "_lever")

    def __init__(self, rotations: ArrayLike, positions: ArrayLike) -> None:
        _, r, p = _frames(np.zeros((np.asarray(positions).shape[0], 6)), rotations, positions)
        self.rotations = r.copy()
        self.positions = p.copy()
        # M = Σ R_i m_i + [p_i]× R_i f_i: one (6, 6N) matrix per robot, one product per tick
        lever = np.zeros((6, 6 * len(p)))
        for i, (rot, pos) in enumerate(zip(r, p)):
            cross = np.array([[0.0, -pos[2], pos[1]], [pos[2], 0.0, -pos[0]], [-pos[1], pos[0], 0.0]])
            lever[:3, 6 * i:6 * i + 3] = rot
            lever[3:, 6 * i:6 * i + 3] = cross @ rot
            lever[3:, 6 * i + 3:6 * i + 6] = rot
        self._lever = lever

    @property
    def count(self) -> int:
        """Number of sensors N."""
        return len(self.positions)

    def combine(self, wrenches: ArrayLike) -> NDArray[np.float64]:
        """(F [N], M [N·m]) of the N readings (shape (N, 6)) about the common frame's origin."""
        w = np.asarray(wrenches, dtype=float)
        if w.shape != (self.count, 6):
            raise ParameterError(f"wrenches must have shape ({self.count}, 6), got {w.shape}")
        return self._lever @ w.ravel()
