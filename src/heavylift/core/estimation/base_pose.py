"""The floating base's pose and velocity from the pelvis IMU and the leg kinematics, soles flat.

The standard assumption of a standing humanoid's state estimator: both soles rest flat on the
floor and neither moves. Each sole's reference point s_i is then a fixed point a_i of the world,
and with the base's orientation R from the IMU and the sole point's position p_i(q) in the base
frame from the encoders (forward kinematics of the robot with its base at the origin),

    a_i = p + R·p_i(q)                        ⇒   p = mean_i (a_i − R·p_i(q))            [m]
    0 = v + ω × (R·p_i) + R·J_i(q)·q̇          ⇒   v = mean_i (−ω × (R·p_i) − R·J_i·q̇)   [m/s]

(ω = R·gyro the angular velocity in the world [rad/s], J_i the sole point's Jacobian in the base
frame [m/rad]). The anchors a_i are set at :meth:`BasePoseEstimator.reset`, the world frame being
the plant's convention: its origin on the floor under the base's start (x = y = 0), its z up, the
soles' points at z = 0 on average.

Where it breaks:

* a sole that lifts, rocks onto an edge or slips moves its a_i: the estimate then drifts by that
  motion (half of it with two soles averaged); a squat with soles flat keeps it, a step does not;
* the IMU's orientation is trusted as it comes: its noise passes into p through the lever p_i
  (about 1 m on TALOS: 1 mrad of tilt is 1 mm of position), and a yaw drift of the attitude
  filter turns the whole estimate about the anchors;
* the gyro's bias enters v through the same lever (1 mrad/s is 1 mm/s); there is no filter here,
  each tick is computed from that tick's readings alone (a kinematic estimate, no drift in p);
* joint flexibility (harmonic drives, the sole's rubber) is not modelled.

Inputs are the encoders and the IMU reading only (what a real robot delivers); the estimator
owns its own kinematic model and never reads a simulator's state.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.estimation.imu import ImuReading
from heavylift.robots.build import BuiltRobot

Vector = NDArray[np.float64]


@dataclass(frozen=True)
class BaseState:
    """The estimated floating base: position [m] and orientation (w, x, y, z) in the world, linear
    velocity in the world [m/s], angular velocity in the base frame [rad/s] (MuJoCo's free-joint
    ``qpos``/``qvel`` layout: :meth:`qpos`, :meth:`qvel`)."""

    pos: Vector
    quat: Vector
    lin_vel: Vector
    ang_vel: Vector
    time: float

    def qpos(self) -> Vector:
        """[x, y, z [m], w, x, y, z [-]]: a free joint's qpos."""
        return np.concatenate([self.pos, self.quat])

    def qvel(self) -> Vector:
        """[v (world) [m/s], ω (base frame) [rad/s]]: a free joint's qvel."""
        return np.concatenate([self.lin_vel, self.ang_vel])


def _rotation(quat: Vector) -> Vector:
    mat = np.zeros(9)
    mujoco.mju_quat2Mat(mat, np.asarray(quat, dtype=float) / np.linalg.norm(quat))
    return mat.reshape(3, 3)


def _cross(a: Vector, b: Vector) -> Vector:
    """a × b of two 3-vectors (np.cross's general machinery costs more than the product)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


class BasePoseEstimator:
    """Base pose and velocity from the IMU and the soles' kinematics (see the module docstring).

    Args:
        built: the robot with active legs and its base fixed at the origin
            (``build_robot(spec, active_legs=True)``); q and q̇ come in its joint order.
    """

    def __init__(self, built: BuiltRobot) -> None:
        self.model = built.model
        self.data = mujoco.MjData(built.model)
        self._qpos_adr = built.qpos_adr
        self._dof_adr = built.dof_adr
        self._bodies = [mujoco.mj_name2id(built.model, mujoco.mjtObj.mjOBJ_BODY, s.body) for s in built.soles]
        if not self._bodies:
            raise ValueError(f"{built.spec.source}: support: the base estimator needs the soles of support: feet")
        self._local = [np.asarray(s.pos, dtype=float) for s in built.soles]
        self._jac = np.zeros((3, built.model.nv))
        self.anchors: Vector | None = None  #: the soles' points in the world, (n, 3) [m]

    def _soles(self, q: Vector) -> tuple[Vector, list[Vector]]:
        """Each sole point in the base frame (n, 3) [m] and its Jacobian on the joints (3, dof) [m/rad]."""
        data = self.data
        data.qpos[self._qpos_adr] = q
        mujoco.mj_kinematics(self.model, data)
        mujoco.mj_comPos(self.model, data)
        points, jacs = [], []
        for body, local in zip(self._bodies, self._local, strict=True):
            point = data.xpos[body] + data.xmat[body].reshape(3, 3) @ local
            mujoco.mj_jac(self.model, data, self._jac, None, point, body)
            points.append(point)
            jacs.append(self._jac[:, self._dof_adr].copy())
        return np.array(points), jacs

    def reset(self, q: Vector, imu: ImuReading) -> None:
        """Fix the anchors: the base above the world origin, the soles' points at z = 0 on average."""
        points, _ = self._soles(np.asarray(q, dtype=float))
        rotated = points @ _rotation(imu.quat).T
        base = np.array([0.0, 0.0, -float(rotated[:, 2].mean())])
        self.anchors = base + rotated

    def update(self, q: Vector, qdot: Vector, imu: ImuReading) -> BaseState:
        """The base's state from this tick's encoders (q [rad], q̇ [rad/s]) and IMU reading."""
        if self.anchors is None:
            self.reset(q, imu)
        assert self.anchors is not None
        points, jacs = self._soles(np.asarray(q, dtype=float))
        rot = _rotation(imu.quat)
        rotated = points @ rot.T
        pos = (self.anchors - rotated).mean(axis=0)
        omega = rot @ imu.gyro
        vel = np.zeros(3)
        for r, j in zip(rotated, jacs, strict=True):
            vel -= _cross(omega, r) + rot @ (j @ qdot)
        vel /= len(jacs)
        quat = np.asarray(imu.quat, dtype=float) / np.linalg.norm(imu.quat)
        return BaseState(pos, quat, vel, np.asarray(imu.gyro, dtype=float).copy(), imu.time)
