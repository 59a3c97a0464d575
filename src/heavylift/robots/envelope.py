"""What a mapped robot can do before a first run: reach, CoM range and planner bounds.

``heavylift robot check`` prints these for any mapping (issue 16, item 5). All positions are in
the base frame of :func:`heavylift.robots.build_robot`'s model (x forward, z up, base at the
origin); heights above the floor add the base's height (:func:`base_height`).

* :func:`reach_envelope` — the palms' reach in the sagittal (x–z) plane: the support function
  ``h(d) = max_q d·p(q)`` of the palm position ``p`` over the arm's joint ranges (trunk at home,
  or with the trunk too), in evenly spaced directions ``d`` of that plane; its extreme points
  bound the x and z a palm can reach. Also the farthest the palm gets from the shoulder (the first
  arm joint's anchor).
* :func:`trunk_com_range` — the robot's CoM x and z over the trunk joints' ranges, arms at home
  (the CoM the BPB and z planners of eqs. 1–2 can ask the trunk for, without a load).
* :func:`suggest_planner_bounds` — eq. 1's ``u_x`` (the support region's front edge less a
  margin) and eq. 2's ``l_z``/``u_z`` (the lowest and highest CoM the trunk reaches while the
  CoM stays ``margin`` inside the support region, above the floor).

The maxima come from a fixed grid or seeded samples refined by projected gradient ascent on the
model's Jacobians, so the same mapping prints the same numbers.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.robots.build import BuiltRobot
from heavylift.robots.spec import Side

Vector = NDArray[np.float64]
#: f(q) -> (value, gradient), q the mapped joints in paper order [rad]
Objective = Callable[[Vector], tuple[float, Vector]]

#: Directions of the sagittal-plane support function (a multiple of 4: ±x and ±z are among them).
DIRECTIONS = 16
#: Best samples each maximisation starts from.
STARTS = 3


@dataclass(frozen=True)
class ReachEnvelope:
    """One palm's reach in the sagittal plane [m] (base frame)."""

    side: Side
    with_trunk: bool  #: the trunk joints moved too (else held at home)
    directions: Vector  #: (k, 2) unit (x, z) directions
    support: Vector  #: (k,) h(d) = max d·(x, z) of the palm
    points: Vector  #: (k, 3) palm position attaining each h(d)
    poses: Vector  #: (k, dof) mapped joints attaining each h(d) [rad]
    shoulder: Vector  #: the first arm joint's anchor at home (3,)
    max_radius: float  #: farthest palm distance from the shoulder [m]
    max_radius_pose: Vector  #: (dof,) the pose attaining it [rad]

    @property
    def x_range(self) -> tuple[float, float]:
        return -self._h(-1.0, 0.0), self._h(1.0, 0.0)

    @property
    def z_range(self) -> tuple[float, float]:
        return -self._h(0.0, -1.0), self._h(0.0, 1.0)

    def _h(self, dx: float, dz: float) -> float:
        i = int(np.argmin(np.abs(self.directions - [dx, dz]).sum(axis=1)))
        return float(self.support[i])


@dataclass(frozen=True)
class ComRange:
    """The robot's CoM over the trunk joints' ranges, arms at home [m] (base frame)."""

    home: Vector  #: CoM at the home pose (3,)
    x: tuple[float, float]
    z: tuple[float, float]
    #: trunk joints [rad] (paper order within the trunk) attaining x_min, x_max, z_min, z_max
    poses: dict[str, Vector]


@dataclass(frozen=True)
class PlannerBounds:
    """Suggested bounds of eqs. 1–2 for this robot [m]; z above the floor."""

    u_x: float  #: support region's front edge − margin
    l_z: float  #: lowest CoM z the trunk reaches with the CoM ``margin`` inside the region
    u_z: float  #: highest such CoM z
    margin: float
    base_height: float  #: the base above the floor the z values include
    l_z_pose: Vector  #: trunk joints attaining l_z [rad]
    u_z_pose: Vector  #: trunk joints attaining u_z [rad]


def finite_range(built: BuiltRobot) -> tuple[Vector, Vector]:
    """Joint ranges [rad] with unlimited (continuous) joints clamped to [−π, π]."""
    lo, hi = built.joint_range.T
    return np.maximum(lo, -math.pi), np.minimum(hi, math.pi)


def lowest_point(built: BuiltRobot) -> float:
    """Lowest z of the robot's collision geoms (their bounding boxes) at the home pose [m]."""
    model = built.model
    data = mujoco.MjData(model)
    data.qpos[built.qpos_adr] = built.home
    mujoco.mj_kinematics(model, data)
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)], dtype=float)
    low = math.inf
    for g in range(model.ngeom):
        if not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        local = model.geom_aabb[g, :3] + corners * model.geom_aabb[g, 3:]
        world = data.geom_xpos[g] + local @ data.geom_xmat[g].reshape(3, 3).T
        low = min(low, float(world[:, 2].min()))
    return low


def base_height(built: BuiltRobot, plate_thickness: float) -> float:
    """The base above the floor [m].

    Feet: the soles' depth below the base. Plate: the plate's thickness, plus the depth of the
    robot's lowest collision point below the base where it hangs below it (a humanoid's locked
    legs: the plate goes under its soles); 0 extra where the base sits on the plate (the paper).
    """
    floor = built.support.floor_z
    if floor is not None:
        return -floor
    return plate_thickness + max(0.0, -lowest_point(built))


def maximise(f: Objective, q0: Vector, lo: Vector, hi: Vector, free: NDArray[np.bool_],
             feasible: Callable[[Vector], bool] | None = None, iters: int = 300) -> tuple[Vector, float]:
    """Projected gradient ascent of ``f`` over the ``free`` joints within [lo, hi] from ``q0``.

    A step is taken only where it improves ``f`` (and keeps ``feasible``); components pushing
    against an active bound are dropped. Returns the best pose and value.
    """
    q = np.clip(q0, lo, hi)
    val, grad = f(q)
    step = 0.2
    for _ in range(iters):
        g = np.where(free, grad, 0.0)
        g[((q <= lo) & (g < 0)) | ((q >= hi) & (g > 0))] = 0.0
        norm = float(np.linalg.norm(g))
        if norm < 1e-12:
            break
        cand = np.clip(q + step * g / norm, lo, hi)
        cval, cgrad = f(cand)
        if cval > val and (feasible is None or feasible(cand)):
            q, val, grad = cand, cval, cgrad
            step = min(1.5 * step, 1.0)
        else:
            step *= 0.5
            if step < 1e-9:
                break
    return q, val


class _Kinematics:
    """Palm positions, CoM and their Jacobians of a built robot at mapped poses (paper order)."""

    def __init__(self, built: BuiltRobot) -> None:
        self.built = built
        self.model = built.model
        self.data = mujoco.MjData(built.model)
        self._jp = np.zeros((3, self.model.nv))
        self._jr = np.zeros((3, self.model.nv))

    def set(self, q: Vector) -> None:
        self.data.qpos[self.built.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def palm(self, side: Side) -> tuple[Vector, Vector]:
        """Palm position (3,) [m] and its Jacobian (3, dof) at the last :meth:`set`."""
        sid = self.built.palm_site[side]
        mujoco.mj_jacSite(self.model, self.data, self._jp, self._jr, sid)
        return self.data.site_xpos[sid].copy(), self._jp[:, self.built.dof_adr].copy()

    def com(self) -> tuple[Vector, Vector]:
        """Robot CoM (3,) [m] and its Jacobian (3, dof) at the last :meth:`set`."""
        base = self.built.base_body
        mujoco.mj_jacSubtreeCom(self.model, self.data, self._jp, base)
        return self.data.subtree_com[base].copy(), self._jp[:, self.built.dof_adr].copy()


def sagittal_directions(k: int = DIRECTIONS) -> Vector:
    """k unit (x, z) directions, counter-clockwise from +x [−]."""
    theta = 2 * math.pi * np.arange(k) / k
    d = np.column_stack([np.cos(theta), np.sin(theta)])
    d[np.abs(d) < 1e-15] = 0.0
    return d


def reach_envelope(built: BuiltRobot, side: Side, with_trunk: bool = False, samples: int = 1500,
                   seed: int = 0, k: int = DIRECTIONS) -> ReachEnvelope:
    """The ``side`` palm's sagittal reach envelope (see the module docstring)."""
    kin = _Kinematics(built)
    lo, hi = finite_range(built)
    free = np.zeros(built.dof, dtype=bool)
    free[built.arm_slices[side]] = True
    if with_trunk:
        free[built.trunk_slice] = True
    rng = np.random.default_rng(seed)
    poses = np.tile(built.home, (samples, 1))
    poses[:, free] = rng.uniform(lo[free], hi[free], size=(samples, int(free.sum())))
    pts = np.empty((samples, 3))
    for i, q in enumerate(poses):
        kin.set(q)
        pts[i] = kin.palm(side)[0]
    dirs = sagittal_directions(k)
    kin.set(built.home)
    shoulder = kin.data.xanchor[built.joint_ids[built.arm_slices[side].start]].copy()

    def along(d3: Vector) -> Objective:
        def f(q: Vector) -> tuple[float, Vector]:
            kin.set(q)
            p, jac = kin.palm(side)
            return float(d3 @ p), d3 @ jac
        return f

    def radius(q: Vector) -> tuple[float, Vector]:
        kin.set(q)
        p, jac = kin.palm(side)
        r = p - shoulder
        n = float(np.linalg.norm(r))
        return n, (r / max(n, 1e-12)) @ jac

    def best(f: Objective, scores: Vector) -> tuple[Vector, float]:
        results = [maximise(f, poses[i], lo, hi, free) for i in np.argsort(scores)[-STARTS:]]
        return max(results, key=lambda qv: qv[1])

    support, points, arg = np.empty(k), np.empty((k, 3)), np.empty((k, built.dof))
    for j, (dx, dz) in enumerate(dirs):
        d3 = np.array([dx, 0.0, dz])
        arg[j], support[j] = best(along(d3), pts @ d3)
        kin.set(arg[j])
        points[j] = kin.palm(side)[0]
    q_r, r_max = best(radius, np.linalg.norm(pts - shoulder, axis=1))
    return ReachEnvelope(side, with_trunk, dirs, support, points, arg, shoulder, r_max, q_r)


def _trunk_grid(lo: Vector, hi: Vector, budget: int = 3000) -> Vector:
    """Every combination of n evenly spaced values per trunk joint, limits included."""
    k = len(lo)
    if k == 0:
        return np.zeros((1, 0))
    n = max(3, int(round(budget ** (1.0 / k))))
    axes = [np.linspace(a, b, n) for a, b in zip(lo, hi, strict=True)]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, k)


def _trunk_sweep(built: BuiltRobot) -> tuple[_Kinematics, Vector, Vector, Vector, Vector, NDArray[np.bool_]]:
    """CoM at every trunk grid pose (arms at home): kinematics, poses, CoMs, lo, hi, free mask."""
    kin = _Kinematics(built)
    lo, hi = finite_range(built)
    ts = built.trunk_slice
    grid = _trunk_grid(lo[ts], hi[ts])
    poses = np.tile(built.home, (len(grid), 1))
    poses[:, ts] = grid
    coms = np.empty((len(poses), 3))
    for i, q in enumerate(poses):
        kin.set(q)
        coms[i] = kin.com()[0]
    free = np.zeros(built.dof, dtype=bool)
    free[ts] = True
    return kin, poses, coms, lo, hi, free


def _com_objective(kin: _Kinematics, axis: int, sign: float) -> Objective:
    def f(q: Vector) -> tuple[float, Vector]:
        kin.set(q)
        c, jac = kin.com()
        return sign * float(c[axis]), sign * jac[axis]
    return f


def trunk_com_range(built: BuiltRobot) -> ComRange:
    """CoM x and z extremes over the trunk joints' ranges, arms at home (module docstring)."""
    kin, poses, coms, lo, hi, free = _trunk_sweep(built)
    kin.set(built.home)
    home = kin.com()[0]
    ts = built.trunk_slice
    out: dict[str, tuple[float, Vector]] = {}
    for name, axis, sign in (("x_min", 0, -1.0), ("x_max", 0, 1.0), ("z_min", 2, -1.0), ("z_max", 2, 1.0)):
        start = poses[int(np.argmax(sign * coms[:, axis]))]
        q, val = maximise(_com_objective(kin, axis, sign), start, lo, hi, free)
        out[name] = (sign * val, q[ts].copy())
    return ComRange(home, (out["x_min"][0], out["x_max"][0]), (out["z_min"][0], out["z_max"][0]),
                    {k: v[1] for k, v in out.items()})


def suggest_planner_bounds(built: BuiltRobot, margin: float, plate_thickness: float) -> PlannerBounds:
    """Eq. 1's u_x and eq. 2's l_z, u_z for this robot (see the module docstring).

    Args:
        margin: kept inside the support region's boundary by u_x and by the CoM's ground
            projection over the poses giving l_z/u_z [m] (``planner.margin``).
        plate_thickness: the plate under the base, for ``support.kind: plate`` [m].

    Raises:
        ValueError: if no trunk pose keeps the CoM ``margin`` inside the region.
    """
    region = built.support
    kin, poses, coms, lo, hi, free = _trunk_sweep(built)
    inside = np.array([region.margin(c[:2]) >= margin for c in coms])
    if not inside.any():
        raise ValueError(f"no trunk pose keeps the CoM {margin} m inside the support region "
                         f"(arms at home)")

    def feasible(q: Vector) -> bool:
        kin.set(q)
        return region.margin(kin.com()[0][:2]) >= margin

    ts = built.trunk_slice
    z = coms[:, 2]
    ends = []
    for sign in (-1.0, 1.0):
        start = poses[inside][int(np.argmax(sign * z[inside]))]
        q, val = maximise(_com_objective(kin, 2, sign), start, lo, hi, free, feasible)
        ends.append((sign * val, q[ts].copy()))
    h = base_height(built, plate_thickness)
    return PlannerBounds(region.front_edge_x - margin, ends[0][0] + h, ends[1][0] + h, margin, h,
                         ends[0][1], ends[1][1])
