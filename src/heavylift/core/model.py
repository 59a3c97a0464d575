"""The controller's own model of the robot: kinematic and dynamic quantities from encoders.

A real controller knows its robot's geometry and masses but not where its loose base plate is:
it works in the fixed-base view, the plate welded to the world. :class:`RobotModel` holds its own
``MjModel``/``MjData`` of a robot (:class:`heavylift.robots.RobotLayout`: the shipped MJCF, or any
mapped URDF/MJCF compiled with its locked joints removed) with the base at its height above the
plate's top face, so its world frame is the scenario's world frame (origin at the centre of the
plate's bottom face).

Every vector and matrix is in the paper's joint order ``[left arm, right arm, trunk]`` (the text
under eq. 8), not MuJoCo's tree order. Nothing here names a robot's joints, palms or sensors: a
:class:`RobotModel` carries its robot's own (:attr:`RobotModel.joint_names`, ...), from its mapping.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Literal

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.core.tasks.stack import stacked_rows
from heavylift.exceptions import ModelError
from heavylift.robots import RobotSpec, load_robot_spec
from heavylift.robots.layout import RobotLayout, robot_layout

Side = Literal["left", "right"]

#: The robot spec: ``robot.spec`` of a scenario names a profile of :mod:`heavylift.robots`
#: (or a YAML path); the shipped robot's is ``robots/kist19.yaml``, beside its MJCF.
DEFAULT_SPEC = "kist19"
SHIPPED_SPEC: RobotSpec = load_robot_spec(DEFAULT_SPEC)
#: Thickness of the default base plate [m]: the robot base (and F/T sensor) sits this high.
DEFAULT_BASE_HEIGHT = 0.02
#: Robot models shipped beside the default one (``robot.model`` may name them).
SHIPPED_ROBOTS = ("robot", "robot_gripper")


def default_robot_path() -> Path:
    """Path of the shipped robot's MJCF (the model file of :data:`SHIPPED_SPEC`)."""
    return Path(SHIPPED_SPEC.model.file)


@functools.lru_cache(maxsize=8)
def nominal_robot_mass(model: str = "", robot: str = "") -> float:
    """m_rob [kg] of the robot a scenario's ``robot.spec`` (``""``: the default robot) and
    ``robot.model`` name: the mass the F/T sensors carry with nothing in the palms, from the model."""
    return RobotModel(robot=layout_for(robot, model)).nominal_mass


def layout_for(spec: str | Path = "", model: str = "", hold: str = "palms") -> RobotLayout:
    """The robot a scenario's ``robot.spec`` (a profile name or mapping YAML; ``""``: the default
    robot) and ``robot.model`` (an MJCF variant written for heavylift; ``""``: the mapping's own)
    name, squeezing with the frames ``hold`` names (``grasp.hold``: palms or forearms)."""
    return robot_layout(spec or DEFAULT_SPEC, robot_model_path(model), hold)


def robot_model_path(model: str) -> Path | None:
    """The MJCF a scenario's ``robot.model`` names: ``""`` the default robot (None), a shipped
    name (``robot_gripper``: the two-finger gripper variant of Table 2), or a file path."""
    if not model:
        return None
    if model in SHIPPED_ROBOTS:
        return default_robot_path().with_name(f"{model}.xml")
    return Path(model)


def actuated_indices(model: mujoco.MjModel, names: tuple[str, ...]) -> tuple[NDArray[np.int_], NDArray[np.int_]]:
    """qpos and dof addresses of the actuated joints ``names`` (a robot's mapped joints), in the
    paper's order.

    Works on the robot alone and on a scene whose free joints (plate, object) add extra
    coordinates, which is why joints are found by name and ``jnt_qposadr``/``jnt_dofadr``.
    """
    qpos, dof = [], []
    for name in names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid < 0:
            raise ModelError(f"robot model has no joint named '{name}'")
        if model.jnt_type[jid] != mujoco.mjtJoint.mjJNT_HINGE:
            raise ModelError(f"joint '{name}' must be revolute (hinge)")
        qpos.append(model.jnt_qposadr[jid])
        dof.append(model.jnt_dofadr[jid])
    return np.asarray(qpos), np.asarray(dof)


def actuator_indices(model: mujoco.MjModel, names: tuple[str, ...]) -> NDArray[np.int_]:
    """Index of the torque actuator driving each joint of ``names``, in the paper's order."""
    by_joint = {int(model.actuator_trnid[a, 0]): a for a in range(model.nu)}
    out = []
    for name in names:
        jid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
        if jid not in by_joint:
            raise ModelError(f"joint '{name}' has no actuator")
        out.append(by_joint[jid])
    return np.asarray(out)


class RobotModel:
    """Fixed-base model of a mapped robot: palm poses, Jacobians, CoM, gravity torques.

    Call :meth:`update` with encoder readings once per control tick, then read the attributes;
    they are views into preallocated arrays, valid until the next :meth:`update`.

    Args:
        model_path: an MJCF of the default robot written for heavylift (default: the shipped one);
            ignored when ``robot`` is given.
        base_height: height of the plate's top face above the floor [m]; the robot's base sits
            :attr:`heavylift.robots.RobotLayout.lift` above it (0 for the shipped robot).
        mass_scale: multiplies every body's mass and inertia, to study a controller whose model
            is off (e.g. 53/52 for a robot 1 kg heavier than the controller thinks).
        mass_error_kg: the same as a mass in kg: the model's mass becomes its nominal mass (the
            MJCF's, :attr:`nominal_mass`) plus this [kg], every body scaled alike.
        robot: the robot (:func:`heavylift.robots.layout.robot_layout`); default: the default
            robot with ``model_path``.
    """

    def __init__(
        self,
        model_path: str | Path | None = None,
        base_height: float = DEFAULT_BASE_HEIGHT,
        mass_scale: float = 1.0,
        mass_error_kg: float = 0.0,
        robot: RobotLayout | None = None,
    ) -> None:
        if not mass_scale > 0:
            raise ModelError(f"mass_scale must be > 0, got {mass_scale}")
        if robot is None:
            robot = robot_layout(DEFAULT_SPEC, Path(model_path) if model_path is not None else None)
        #: the robot this model is of (names of its joints, palms, F/T sensors; its support)
        self.layout = robot
        self.path = robot.source
        self.model = robot.model()
        self.data = mujoco.MjData(self.model)
        #: the actuated joints in the paper's order [left arm, right arm, trunk]
        self.joint_names: tuple[str, ...] = robot.joint_names
        base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, robot.base)
        if base < 0:
            raise ModelError(f"{self.path}: robot model has no body named '{robot.base}'")
        self._base = base
        #: m_rob of the MJCF as written, before any mass error [kg]
        self.nominal_mass: float = float(self.model.body_subtreemass[base])
        if mass_error_kg:
            mass_scale *= (self.nominal_mass + mass_error_kg) / self.nominal_mass
            if not mass_scale > 0:
                raise ModelError(f"mass_error_kg {mass_error_kg} leaves the robot no mass")
        #: height of the robot base, and of a plate's F/T sensor under it, above the floor [m]
        self.base_height = float(base_height + robot.lift)
        self.model.body_pos[base] = (0.0, 0.0, self.base_height)
        self.model.body_mass[:] *= mass_scale
        self.model.body_inertia[:] *= mass_scale
        mujoco.mj_setConst(self.model, self.data)
        try:
            self._qadr, self._dadr = actuated_indices(self.model, self.joint_names)
        except ModelError as err:  # name the file, as every other model error does
            raise ModelError(f"{self.path}: {err}") from None
        self._palm = {s: self._site(n) for s, n in robot.palm_sites.items()}
        #: the F/T sites (one under a plate's base, one per sole for feet), in the mapping's order
        self.ft_sites: tuple[int, ...] = tuple(self._site(n) for n in robot.ft_sites)
        self.mass: float = float(self.model.body_subtreemass[base])
        self.joint_range: NDArray[np.float64] = self.model.jnt_range[
            [self.model.dof_jntid[d] for d in self._dadr]
        ].copy()
        act = actuator_indices(self.model, self.joint_names)
        self.torque_limit: NDArray[np.float64] = np.abs(self.model.actuator_ctrlrange[act]).max(axis=1)
        nv = self.model.nv
        # MuJoCo writes Jacobians in its tree order (trunk first); they are stacked here so one
        # column permutation per tick gives them all in the paper's order.
        stack_size, rows = stacked_rows()
        self._jac_tree = np.zeros((stack_size, nv))
        self._bias = np.zeros(nv)
        #: number of actuated joints (of the robot spec's mapping)
        self.num_joints = len(self.joint_names)
        self.q = np.zeros(self.num_joints)
        self.qdot = np.zeros(self.num_joints)
        #: All task Jacobians stacked (rows x joints): left palm (linear, angular), right palm, CoM
        #: (:func:`heavylift.core.tasks.stack.stacked_rows`).
        self.jacobian = np.zeros((stack_size, self.num_joints))
        #: Palm Jacobians 6xn (rows: linear [m/s], angular [rad/s]) at the palm-centre sites
        #: (views into :attr:`jacobian`).
        self.palm_jacobian: dict[Side, NDArray[np.float64]] = {
            "left": self.jacobian[rows["left_palm"]], "right": self.jacobian[rows["right_palm"]],
        }
        #: Robot CoM Jacobian, 3xn [m/rad] (a view into :attr:`jacobian`).
        self.com_jacobian = self.jacobian[rows["com"]]
        #: Gravity torques g(q) of the robot alone [N·m] (eq. 8's g_rob).
        self.gravity = np.zeros(self.num_joints)
        self.com = np.zeros(3)
        self.com_velocity = np.zeros(3)
        # MjData's arrays are persistent buffers: holding views saves a wrapper per access
        self._qpos = self.data.qpos
        self._site_xpos = self.data.site_xpos
        self._site_xmat = self.data.site_xmat
        left, right = self._palm["left"], self._palm["right"]
        # adjacent site ids (as in the shipped MJCF) give views, others a fancy-indexed copy
        self._palm_ids: slice | NDArray[np.int_] = (
            slice(left, left + 2) if right == left + 1 else np.array([left, right]))
        self._subtree_com = self.data.subtree_com[self._base]
        j = self._jac_tree
        lp, rp = rows["left_palm"].start, rows["right_palm"].start
        self._jac_views = ((j[lp:lp + 3], j[lp + 3:lp + 6], self._palm["left"]),
                           (j[rp:rp + 3], j[rp + 3:rp + 6], self._palm["right"]))
        self._jac_com = j[rows["com"]]

    def _site(self, name: str) -> int:
        sid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if sid < 0:
            raise ModelError(f"{self.path}: robot model has no site named '{name}'")
        return sid

    def home_pose(self) -> NDArray[np.float64]:
        """The MJCF's ``home`` keyframe in paper order (all zeros if there is none) [rad]."""
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "home")
        if key < 0:
            return np.zeros(self.num_joints)
        return self.model.key_qpos[key][self._qadr].copy()

    def update(self, q: NDArray[np.float64], qdot: NDArray[np.float64]) -> None:
        """Recompute every quantity at joint positions ``q`` [rad] and velocities ``qdot`` [rad/s]."""
        m, d = self.model, self.data
        self.q[:] = q
        self.qdot[:] = qdot
        self._qpos.put(self._qadr, q)  # qpos[qadr] = q, without the index parsing
        # qvel stays zero in this MjData so that mj_rne returns pure gravity torques.
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)  # mj_jac* read cdof and subtree_com from here
        for jac_p, jac_r, sid in self._jac_views:
            mujoco.mj_jacSite(m, d, jac_p, jac_r, sid)
        mujoco.mj_jacSubtreeCom(m, d, self._jac_com, self._base)
        self._jac_tree.take(self._dadr, axis=1, out=self.jacobian)
        mujoco.mj_rne(m, d, 0, self._bias)
        self._bias.take(self._dadr, out=self.gravity)
        self.com[:] = self._subtree_com
        np.dot(self.com_jacobian, qdot, out=self.com_velocity)

    def body_rotation(self, name: str) -> NDArray[np.float64]:
        """The rotation (3×3, world frame) of the model's body ``name`` at the last :meth:`update`."""
        return self.data.xmat[self._body(name)].reshape(3, 3)

    def body_angular_jacobian(self, name: str) -> NDArray[np.float64]:
        """The angular Jacobian J_ω (3 × n, paper joint order) of body ``name`` at the last
        :meth:`update` (a new array) [rad/s per rad/s]."""
        jacr = np.zeros((3, self.model.nv))
        mujoco.mj_jacBody(self.model, self.data, None, jacr, self._body(name))
        return jacr.take(self._dadr, axis=1)

    def _body(self, name: str) -> int:
        bid = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if bid < 0:
            raise ModelError(f"{self.path}: robot model has no body named '{name}'")
        return int(bid)

    def palm_positions(self) -> NDArray[np.float64]:
        """Both palm-centre positions, rows left and right (2x3; do not modify) [m]."""
        return self._site_xpos[self._palm_ids]

    def palm_rotations(self) -> NDArray[np.float64]:
        """Both palm rotation matrices (2x3x3; do not modify)."""
        return self._site_xmat[self._palm_ids].reshape(2, 3, 3)

    def palm_position(self, side: Side) -> NDArray[np.float64]:
        """Palm-centre position in the world frame [m]."""
        return self.data.site_xpos[self._palm[side]]

    def palm_rotation(self, side: Side) -> NDArray[np.float64]:
        """Palm frame rotation matrix (3x3, columns = palm axes in the world)."""
        return self.data.site_xmat[self._palm[side]].reshape(3, 3)

