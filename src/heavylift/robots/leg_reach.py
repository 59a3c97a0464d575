"""How low the legs take the robot: the lowest pelvis and palm heights with both soles flat.

A squat in the sagittal plane: both legs alike (mirror images), each leg's pitch joints (those
whose axis is the base's y axis at the home pose, e.g. hip, knee and ankle pitch) move, the other
leg joints stay at home. The pelvis stays upright and the soles stay flat and level (each sole
keeps the orientation it has at home relative to the base): with parallel pitch axes that is one
equation, Σ φ_i = Σ φ_i(home) over the physical pitch angles φ_i = a_i·θ_i (a_i = ±1 the axis's
sense along y), which the last pitch joint of each leg (the ankle) solves. The free pitch joints
are searched over their ranges (a grid, then a finer grid about the best cell), and a pose counts
if every joint is within its range and the robot's CoM, arms at home and no load, lies ``margin``
inside the soles' hull.

The pelvis height is the base origin above the floor (the soles' plane) [m]; a palm's height is
its site above the floor with the arms and trunk at home [m]. With the pelvis upright, the palms'
reach over the arm ranges (:mod:`heavylift.robots.envelope`, base frame) moves down by the same
drop. Self-collision (a thigh against the belly) is ignored: the numbers bound what a squat can
reach, they do not say the pose is collision-free.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.robots.build import BuiltRobot
from heavylift.robots.spec import SIDES, FeetSupport, Sole
from heavylift.robots.support import SupportRegion, convex_hull, resolved_soles, sole_box

Vector = NDArray[np.float64]

#: |axis · y| above this makes a leg joint a pitch joint [-].
PITCH_AXIS = 0.9
#: grid points per free pitch joint, coarse then fine [-]
COARSE, FINE = 41, 21


@dataclass(frozen=True)
class SquatPose:
    """One pose of the squat: the leg joints' angles [rad] and what they give [m]."""

    q: Vector  #: every joint of the active-legs build, its order (:attr:`BuiltRobot.joint_names`)
    pelvis_height: float  #: base origin above the soles' plane [m]
    palm_height: float  #: the lower palm above the soles' plane, arms at home [m]
    com_margin: float  #: the CoM's distance inside the soles' hull [m]


@dataclass(frozen=True)
class LegReach:
    """The squat's extremes and the locked stance they compare with."""

    pitch_joints: tuple[tuple[str, ...], tuple[str, ...]]  #: per leg, the pitch joints hip to ankle
    standing: SquatPose  #: the home pose (the legs as a locked build holds them)
    lowest_pelvis: SquatPose
    lowest_palm: SquatPose
    margin: float  #: [m]


def _pitch_joints(built: BuiltRobot, data: mujoco.MjData) -> list[list[tuple[int, float]]]:
    """Per leg, (index in the build's vectors, axis sense along y) of each pitch joint, hip to ankle."""
    out = []
    for side in SIDES:
        leg = []
        for name in built.spec.legs[side]:
            i = built.joint_names.index(name)
            axis_y = float(data.xaxis[built.joint_ids[i], 1])
            if abs(axis_y) > PITCH_AXIS:
                leg.append((i, float(np.sign(axis_y))))
        if len(leg) < 2:
            raise ValueError(f"the {side} leg has {len(leg)} pitch joint(s) (axis along the base's y at home); "
                             "a squat needs at least two (a knee and an ankle)")
        out.append(leg)
    if len(out[0]) != len(out[1]):
        raise ValueError("the legs have different numbers of pitch joints: no mirror-image squat")
    return out


def _soles(built: BuiltRobot, data: mujoco.MjData) -> tuple[Sole, ...]:
    """The soles: the mapping's (feet support), else each leg's last body's collision box."""
    if isinstance(built.spec.support, FeetSupport):
        return resolved_soles(built.spec.support, built.model, data)
    last = [built.joint_names.index(built.spec.legs[s][-1]) for s in SIDES]
    bodies = [mujoco.mj_id2name(built.model, mujoco.mjtObj.mjOBJ_BODY, built.model.jnt_bodyid[built.joint_ids[i]])
              for i in last]
    return tuple(sole_box(b, built.model, data) for b in bodies)


class _Squat:
    """Kinematics of the active-legs build at squat poses (base fixed upright at the origin)."""

    def __init__(self, built: BuiltRobot) -> None:
        self.built = built
        self.model = built.model
        self.data = mujoco.MjData(built.model)
        self.home = built.home.copy()
        self._set(self.home)
        self.pitch = _pitch_joints(built, self.data)
        self.soles = _soles(built, self.data)
        self.sole_bodies = [mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, s.body) for s in self.soles]
        self.phi_home = np.array([a * self.home[i] for i, a in self.pitch[0]])
        lo, hi = built.joint_range.T
        # physical pitch range of each pitch joint, both legs at once
        self.phi_lo = np.max([[min(a * lo[i], a * hi[i]) for i, a in leg] for leg in self.pitch], axis=0)
        self.phi_hi = np.min([[max(a * lo[i], a * hi[i]) for i, a in leg] for leg in self.pitch], axis=0)

    def _set(self, q: Vector) -> None:
        self.data.qpos[self.built.qpos_adr] = q
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)

    def pose(self, free_phi: Vector) -> Vector | None:
        """All joints for the free pitch angles (the last, the ankle, levels the soles); None if out of range."""
        ankle = self.phi_home[-1] - float(np.sum(free_phi - self.phi_home[:-1]))
        if not self.phi_lo[-1] <= ankle <= self.phi_hi[-1]:
            return None
        phi = np.append(free_phi, ankle)
        q = self.home.copy()
        for leg in self.pitch:
            for (i, a), angle in zip(leg, phi, strict=True):
                q[i] = a * angle
        return q

    def _corners(self) -> Vector:
        out = []
        for sole, bid in zip(self.soles, self.sole_bodies, strict=True):
            assert sole.size is not None and sole.pos is not None
            hx, hy = sole.size[0] / 2, sole.size[1] / 2
            local = np.array([[sx * hx, sy * hy, 0.0] for sx in (-1, 1) for sy in (-1, 1)]) + np.asarray(sole.pos)
            out.append(self.data.xpos[bid] + local @ self.data.xmat[bid].reshape(3, 3).T)
        return np.vstack(out)

    def evaluate(self, q: Vector) -> SquatPose:
        self._set(q)
        corners = self._corners()
        floor = float(corners[:, 2].mean())  # flat soles: every corner at this height in the base frame
        hull = SupportRegion("feet", None, convex_hull(corners[:, :2]), floor)
        com = self.data.subtree_com[self.built.base_body]
        palms = [float(self.data.site_xpos[self.built.palm_site[s], 2]) for s in SIDES]
        return SquatPose(q.copy(), -floor, min(palms) - floor, hull.margin(com[:2]))


def _search(squat: _Squat, score: str, margin: float) -> SquatPose:
    """The feasible pose of least ``score`` (``pelvis_height`` or ``palm_height``): coarse grid, then fine."""
    lo, hi = squat.phi_lo[:-1], squat.phi_hi[:-1]
    best: SquatPose | None = None
    centre, half = (lo + hi) / 2, (hi - lo) / 2
    for n in (COARSE, FINE, FINE):
        axes = [np.linspace(max(lo[k], centre[k] - half[k]), min(hi[k], centre[k] + half[k]), n)
                for k in range(len(lo))]
        for free in np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(lo)):
            q = squat.pose(free)
            if q is None:
                continue
            pose = squat.evaluate(q)
            if pose.com_margin >= margin and (best is None or getattr(pose, score) < getattr(best, score)):
                best = pose
        if best is None:
            raise ValueError(f"no squat pose keeps the CoM {margin} m inside the soles' hull")
        centre = np.array([a * best.q[i] for i, a in squat.pitch[0][:-1]])
        half = 2.0 * np.array([ax[1] - ax[0] if len(ax) > 1 else 0.0 for ax in axes])  # two cells about the best
    assert best is not None
    return best


def leg_reach(built: BuiltRobot, margin: float = 0.02) -> LegReach:
    """The squat's lowest pelvis and palm poses for an active-legs build (see the module docstring).

    Args:
        built: ``build_robot(spec, active_legs=True)``.
        margin: the CoM's least distance inside the soles' hull [m].

    Raises:
        ValueError: the legs have too few pitch joints, or no pose keeps the CoM inside.
    """
    if not built.spec.legs or built.spec.legs["left"][0] not in built.joint_names:
        raise ValueError("leg reach needs a build with active legs (build_robot(spec, active_legs=True))")
    squat = _Squat(built)
    names = tuple(tuple(built.joint_names[i] for i, _ in leg) for leg in squat.pitch)
    return LegReach((names[0], names[1]), squat.evaluate(squat.home), _search(squat, "pelvis_height", margin),
                    _search(squat, "palm_height", margin), margin)
