"""Compile a mapped robot into a fixed-base MuJoCo model with the index maps the controller needs.

:func:`build_robot` takes a :class:`~heavylift.robots.spec.RobotSpec` and, through MuJoCo's
``MjSpec`` editing API, produces a model where

* the base body is welded at the world origin (world frame = base frame; a free joint on it is
  removed) — the controller's fixed-base view (docs/design.md, "Frames and units");
* every joint not in ``trunk``/``arms`` is removed and its body re-posed at the locked value, so
  legs, head and gripper fingers are rigid parts of their parent links (as Pinocchio's
  ``buildReducedModel`` does), and only the mapped joints remain: ``nq = nv = dof``;
* one torque motor per mapped joint, in the paper's order, limited to ±``torque_limits``
  (the file's own actuators, sensors, keyframes and tendons are dropped: they may refer to removed
  joints); a ``home`` keyframe from the mapping;
* a palm site at each palm's ``pos`` (the body's orientation), and a flat collision pad where the
  mapping gives ``pad``;
* F/T sites with force and torque sensors: for a plate, one at the base body's origin ("under the
  base"); for feet, one per sole as the mapping says;
* an IMU site at the base body's origin (the pelvis) with MuJoCo's ``framequat``, ``gyro`` and
  ``accelerometer`` sensors (:data:`IMU_SENSORS`): what the plant's IMU model
  (:mod:`heavylift.sim.imu`) reads. Sensors change no physics: a model with them steps the same bits.

Nothing about a particular robot is written here: names, masses and limits come from the files.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import RobotSpecError
from heavylift.robots import source
from heavylift.robots.spec import SIDES, FeetSupport, Palm, RobotSpec, Side, Sole
from heavylift.robots.support import SupportRegion, resolved_soles, support_region

#: Name prefix of every element heavylift adds to a model.
PREFIX = "hl_"
#: Contact parameters of an added palm pad: those of the shipped robot's flat palms (robot.xml's
#: ``palm`` class): soft-contact torsional/rolling friction for a squeeze grasp (condim 6).
PAD_CONDIM = 6
PAD_FRICTION = [1.0, 0.02, 0.002]
PAD_SOLREF = [0.002, 1.0]
PAD_SOLIMP = [0.99, 0.999, 0.001, 0.5, 2.0]
#: The IMU's site on the base body and its sensors: orientation (world, w x y z), angular
#: velocity [rad/s] and specific force [m/s²], both in the IMU's frame.
IMU_SITE = f"{PREFIX}imu"
IMU_SENSORS = (f"{PREFIX}imu_quat", f"{PREFIX}imu_gyro", f"{PREFIX}imu_accel")


@dataclass(frozen=True)
class BuiltRobot:
    """The compiled robot and where each mapped quantity lives in it.

    Arrays are in the paper's joint order ``[left arm, right arm, trunk]`` (:attr:`joint_names`),
    followed by ``[left leg, right leg]`` in a build with active legs.
    """

    spec: RobotSpec
    model: mujoco.MjModel
    mjspec: mujoco.MjSpec  #: the edited spec (``mjspec.to_xml()`` gives the MJCF)
    joint_names: tuple[str, ...]
    joint_ids: NDArray[np.int_]
    qpos_adr: NDArray[np.int_]
    dof_adr: NDArray[np.int_]
    actuator_ids: NDArray[np.int_]  #: the motor driving each mapped joint
    palm_site: Mapping[Side, int]
    palm_normal: Mapping[Side, NDArray[np.float64]]  #: outward pad normal in the palm frame
    base_body: int
    ft_sites: tuple[int, ...]  #: one for a plate, one per sole for feet
    ft_sensors: tuple[tuple[str, str], ...]  #: (force, torque) sensor names per F/T site
    torque_limit: NDArray[np.float64]  #: [N·m]
    joint_range: NDArray[np.float64]  #: (dof, 2) [rad]; ±inf where unlimited
    home: NDArray[np.float64]  #: [rad]
    mass: float  #: the robot's mass: the base body's subtree [kg]
    mass_above_ft: float  #: mass the F/T sensors carry: ``mass`` less the bodies below them [kg]
    support: SupportRegion
    #: body pairs whose collision geoms touch at the home pose (overlapping link meshes, rigid
    #: locked clusters), excluded from contact so the robot does not push itself apart
    excluded_pairs: tuple[tuple[str, str], ...] = ()
    #: ``support: feet``: every sole as an explicit rectangle in its body's frame (as the mapping
    #: gives it, or from the sole body's collision geoms); empty on a plate
    soles: tuple[Sole, ...] = ()

    @property
    def dof(self) -> int:
        return len(self.joint_names)

    @property
    def arm_slices(self) -> dict[Side, slice]:
        """Where each arm's joints sit in the paper-order vectors."""
        n_left = len(self.spec.arms["left"])
        n_right = len(self.spec.arms["right"])
        return {"left": slice(0, n_left), "right": slice(n_left, n_left + n_right)}

    @property
    def trunk_slice(self) -> slice:
        start = self.spec.arm_joint_count
        return slice(start, start + len(self.spec.trunk))

    def to_xml(self) -> str:
        """The compiled robot as MJCF text (absolute mesh paths)."""
        return str(self.mjspec.to_xml())


def _quat_mul(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros(4)
    mujoco.mju_mulQuat(out, a, b)
    return out


def _rotate(q: NDArray[np.float64], v: NDArray[np.float64]) -> NDArray[np.float64]:
    out = np.zeros(3)
    mujoco.mju_rotVecQuat(out, v, q)
    return out


def _lock_joints(spec: RobotSpec, mj: mujoco.MjSpec, m0: mujoco.MjModel, fail: type[RobotSpecError],
                 mapped_names: tuple[str, ...]) -> None:
    """Remove every joint not in ``mapped_names``, re-posing its body at the locked value
    (:meth:`~heavylift.robots.spec.RobotSpec.locked_value`: qpos0 + value − ref)."""
    mapped = set(mapped_names)
    by_body: dict[str, list[mujoco.MjsJoint]] = {}
    for j in mj.joints:
        by_body.setdefault(j.parent.name, []).append(j)
    for body_name, joints in by_body.items():
        locked = [j for j in joints if j.name not in mapped]
        if not locked:
            continue
        if len(locked) != len(joints):
            names = ", ".join(j.name for j in joints)
            raise fail(f"{spec.source}: locked: body '{body_name}' carries mapped and unmapped joints "
                       f"({names}); lock all of them or map all of them")
        bid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_BODY, body_name)
        pos = m0.body_pos[bid].copy()
        quat = m0.body_quat[bid].copy()
        for j in locked:
            jid = mujoco.mj_name2id(m0, mujoco.mjtObj.mjOBJ_JOINT, j.name)
            jtype = int(m0.jnt_type[jid])
            if jtype in (int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)):
                qadr = m0.jnt_qposadr[jid]
                # the model's body pose holds at qpos0 (the joint's ref); move it to the locked value
                delta = spec.locked_value(j.name) - float(m0.qpos0[qadr])
                axis = m0.jnt_axis[jid]
                if jtype == int(mujoco.mjtJoint.mjJNT_SLIDE):
                    pos = pos + _rotate(quat, axis * delta)
                else:
                    anchor = pos + _rotate(quat, m0.jnt_pos[jid])
                    rot = np.zeros(4)
                    mujoco.mju_axisAngle2Quat(rot, axis, delta)
                    quat = _quat_mul(quat, rot)
                    pos = anchor - _rotate(quat, m0.jnt_pos[jid])
            mj.delete(j)
        body = mj.body(body_name)
        body.pos = pos
        body.quat = quat
        body.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT


def _pad_quat(normal: NDArray[np.float64]) -> NDArray[np.float64]:
    """Pad box orientation in the body: z along the normal, x along the body's x projected onto the pad."""
    z = normal / np.linalg.norm(normal)
    x = np.array([1.0, 0.0, 0.0]) - z[0] * z
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, np.column_stack([x, y, z]).ravel())
    return quat


def _add_palm(mj: mujoco.MjSpec, side: Side, palm: Palm) -> None:
    body = mj.body(palm.body)
    body.add_site(name=f"{PREFIX}palm_{side}", pos=list(palm.pos), size=[0.012, 0.012, 0.012],
                  rgba=[1.0, 0.3, 0.1, 1.0])
    if palm.pad is None:
        return
    length, width, thickness = palm.pad
    normal = np.asarray(palm.normal)
    geom = body.add_geom(name=f"{PREFIX}palm_pad_{side}", type=mujoco.mjtGeom.mjGEOM_BOX,
                         size=[length / 2, width / 2, thickness / 2],
                         pos=list(np.asarray(palm.pos) - normal * thickness / 2),
                         quat=list(_pad_quat(normal)), density=0.0, contype=1, conaffinity=1,
                         rgba=[0.2, 0.2, 0.22, 1.0])
    geom.condim = PAD_CONDIM
    geom.friction = PAD_FRICTION
    geom.solref = PAD_SOLREF
    geom.solimp = PAD_SOLIMP


def _add_ft(spec: RobotSpec, mj: mujoco.MjSpec) -> list[str]:
    """Add the F/T sites and their sensors; return the site names in order."""
    sites: list[str] = []
    if isinstance(spec.support, FeetSupport):
        for i, ft in enumerate(spec.support.ft):
            if ft.site is not None:
                sites.append(ft.site)
            else:
                name = f"{PREFIX}ft_{i}"
                mj.body(ft.body).add_site(name=name, pos=list(ft.pos), size=[0.02, 0.02, 0.02])
                sites.append(name)
    else:
        name = f"{PREFIX}ft_0"
        mj.body(spec.base).add_site(name=name, pos=[0.0, 0.0, 0.0], size=[0.02, 0.02, 0.02])
        sites.append(name)
    for i, site in enumerate(sites):
        mj.add_sensor(name=f"{PREFIX}ft_force_{i}", type=mujoco.mjtSensor.mjSENS_FORCE,
                      objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
        mj.add_sensor(name=f"{PREFIX}ft_torque_{i}", type=mujoco.mjtSensor.mjSENS_TORQUE,
                      objtype=mujoco.mjtObj.mjOBJ_SITE, objname=site)
    return sites


def _add_imu(spec: RobotSpec, mj: mujoco.MjSpec) -> None:
    """The IMU site at the base body's origin and its three sensors (:data:`IMU_SENSORS`)."""
    mj.body(spec.base).add_site(name=IMU_SITE, pos=[0.0, 0.0, 0.0], size=[0.015, 0.015, 0.015])
    site = mujoco.mjtObj.mjOBJ_SITE
    for name, kind in zip(IMU_SENSORS, (mujoco.mjtSensor.mjSENS_FRAMEQUAT, mujoco.mjtSensor.mjSENS_GYRO,
                                        mujoco.mjtSensor.mjSENS_ACCELEROMETER), strict=True):
        mj.add_sensor(name=name, type=kind, objtype=site, objname=IMU_SITE)


def _strip(mj: mujoco.MjSpec) -> None:
    """Drop the file's actuators, sensors, keyframes, tendons and joint equalities."""
    for group in (mj.actuators, mj.sensors, mj.keys, mj.tendons, mj.equalities):
        for item in list(group):
            mj.delete(item)


def _compile(mj: mujoco.MjSpec, spec: RobotSpec) -> mujoco.MjModel:
    """Compile; a mesh MuJoCo finds too thin for a volume inertia gets a shell inertia instead.

    Only where the geoms carry no mass (``inertiafromgeom="false"``, every URDF here): the mesh's
    own inertia is then never used, and an open or flat mesh (a scanned hand cap) must not stop
    the model from compiling. Every other compile error is one line naming the mapping.
    """
    return compile_thin_as_shell(mj, f"{spec.source}: model: MuJoCo cannot compile '{spec.model.file.name}': ",
                                 massless_geoms_only=True)


def compile_thin_as_shell(mj: mujoco.MjSpec, failure: str, massless_geoms_only: bool) -> mujoco.MjModel:
    """Compile ``mj``, giving each mesh MuJoCo finds too thin for a volume inertia a shell inertia
    and trying again (with ``massless_geoms_only``, only where the geoms carry no mass); any other
    compile error is one :class:`RobotSpecError` line, ``failure`` followed by MuJoCo's words."""
    while True:
        try:
            return mj.compile()
        except ValueError as err:
            text = " ".join(str(err).split())
            thin = re.search(r"mesh volume is too small: (\S+)", text)
            mesh = mj.mesh(thin.group(1)) if thin else None
            massless = mj.compiler.inertiafromgeom == mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
            if (mesh is not None and mesh.inertia != mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
                    and (massless or not massless_geoms_only)):
                mesh.inertia = mujoco.mjtMeshInertia.mjMESH_INERTIA_SHELL
                continue
            raise RobotSpecError(failure + text) from None


def _exclude_touching(mj: mujoco.MjSpec, model: mujoco.MjModel,
                      qpos: NDArray[np.float64]) -> tuple[tuple[str, str], ...]:
    """Add a contact exclude for each body pair in contact at ``qpos``; return the pairs."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    pairs = set()
    for c in data.contact[: data.ncon]:
        names = sorted(mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[g])
                       for g in (c.geom1, c.geom2))
        pairs.add((names[0], names[1]))
    for a, b in sorted(pairs):
        mj.add_exclude(bodyname1=a, bodyname2=b)
    return tuple(sorted(pairs))


def _mass_above(model: mujoco.MjModel, base: int, ft_sites: tuple[int, ...]) -> float:
    """Robot mass less the subtrees hanging under each F/T site's body (the feet under ankle sensors)."""
    below = sum(float(model.body_subtreemass[model.site_bodyid[s]]) for s in ft_sites
                if model.site_bodyid[s] != base)
    return float(model.body_subtreemass[base]) - below


def build_robot(spec: RobotSpec, active_legs: bool = False) -> BuiltRobot:
    """Compile ``spec`` into a fixed-base :class:`BuiltRobot` (see the module docstring).

    ``active_legs``: the mapping's ``legs:`` joints are mapped too, after the paper's order
    (``[left arm, right arm, trunk, left leg, right leg]``, each hip to ankle), with motors and
    their torque limits, starting at their ``home:`` values; without it they are locked there.
    """
    def fail(key: str, why: str) -> RobotSpecError:
        return RobotSpecError(f"{spec.source}: {key}: {why}")

    if active_legs and not spec.legs:
        raise fail("legs", "active legs asked of a mapping without legs: {left: [...], right: [...]}")
    names = spec.joint_names + (spec.leg_joints if active_legs else ())
    mj = source.load_spec(spec.model.file, spec.model.packages, fail)
    _strip(mj)
    m0 = _compile(mj, spec)
    _lock_joints(spec, mj, m0, RobotSpecError, names)
    base = mj.body(spec.base)
    base.pos = [0.0, 0.0, 0.0]
    base.quat = [1.0, 0.0, 0.0, 0.0]
    base.alt.type = mujoco.mjtOrientation.mjORIENTATION_QUAT
    for side in SIDES:
        _add_palm(mj, side, spec.palms[side])
    ft_site_names = _add_ft(spec, mj)
    _add_imu(spec, mj)
    for name in names:
        lim = spec.torque_limits[name]
        mj.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT,
                        ctrllimited=mujoco.mjtLimited.mjLIMITED_TRUE, ctrlrange=[-lim, lim])
    key = mj.add_key(name="home", qpos=[0.0] * len(names))
    model = _compile(mj, spec)  # MuJoCo caches the meshes: the compiles below are fast

    obj = mujoco.mjtObj
    jids = np.array([mujoco.mj_name2id(model, obj.mjOBJ_JOINT, n) for n in names])
    qadr = model.jnt_qposadr[jids].copy()
    home = np.array([spec.home.get(n, 0.0) for n in names])
    qpos = np.zeros(model.nq)
    qpos[qadr] = home
    key.qpos = list(qpos)
    model.key_qpos[0] = qpos
    rng = np.where(model.jnt_limited[jids, None].astype(bool), model.jnt_range[jids], [-np.inf, np.inf])
    base_id = mujoco.mj_name2id(model, obj.mjOBJ_BODY, spec.base)
    ft_sites = tuple(mujoco.mj_name2id(model, obj.mjOBJ_SITE, s) for s in ft_site_names)
    excluded = _exclude_touching(mj, model, qpos)
    if excluded:
        model = _compile(mj, spec)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    try:
        region = support_region(spec.support, model, data)
        soles = resolved_soles(spec.support, model, data) if isinstance(spec.support, FeetSupport) else ()
    except ValueError as err:
        raise fail("support.soles", str(err)) from None
    return BuiltRobot(
        spec=spec, model=model, mjspec=mj, joint_names=names, joint_ids=jids,
        qpos_adr=qadr, dof_adr=model.jnt_dofadr[jids].copy(),
        actuator_ids=np.array([mujoco.mj_name2id(model, obj.mjOBJ_ACTUATOR, n) for n in names]),
        palm_site={s: mujoco.mj_name2id(model, obj.mjOBJ_SITE, f"{PREFIX}palm_{s}") for s in SIDES},
        palm_normal={s: np.asarray(spec.palms[s].normal, dtype=float) for s in SIDES},
        base_body=base_id, ft_sites=ft_sites,
        ft_sensors=tuple((f"{PREFIX}ft_force_{i}", f"{PREFIX}ft_torque_{i}") for i in range(len(ft_sites))),
        torque_limit=np.array([spec.torque_limits[n] for n in names]),
        joint_range=rng, home=home, mass=float(model.body_subtreemass[base_id]),
        mass_above_ft=_mass_above(model, base_id, ft_sites),
        support=region, excluded_pairs=excluded, soles=soles,
    )
