"""A run log replayed on the plant's scene: joint and free-body poses set per tick, the measured ZMP,
the robot CoM and the support's boundary (the plate's edge, or the hull of a standing robot's soles)
drawn as marks, and the ticks chosen for snapshots."""

from __future__ import annotations

import math
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.analysis.support_metrics import support_margins
from heavylift.core.model import actuated_indices
from heavylift.exceptions import ModelError, RunFolderError
from heavylift.robots.layout import RobotLayout
from heavylift.robots.support import SupportRegion
from heavylift.scenario.run_folder import run_layout
from heavylift.sim.feet import BASE_FREE, feet_layout
from heavylift.sim.scene import finger_qpos_addresses

#: Log channels a replay reads (the rest of the log is never loaded).
LOG_FILE = "log.npz"
SCENE_FILE = "scene.xml"
REPLAY_CHANNELS = ("t", "phase", "phases", "q", "palm", "plate_pos", "plate_quat", "object_pos",
                   "object_quat", "zmp_ft", "com", "finger_q")


#: Of those, the ones a log may lack: no object, no gripper (or a log older than ``finger_q``).
OPTIONAL_CHANNELS = ("object_pos", "object_quat", "finger_q")


ZMP_RGBA = (0.85, 0.1, 0.1, 1.0)  # tab:red-like, as the F/T ZMP in the run plots


COM_RGBA = (0.05, 0.05, 0.05, 1.0)  # black, as the actual CoM in the run plots


EDGE_RGBA = (1.0, 0.85, 0.1, 1.0)


#: The robot's base housing is drawn see-through: the ZMP and CoM marks lie under it.
BASE_ALPHA = 0.18


MARKER_RADIUS = 0.03  # [m]


MARKER_LIFT = 0.0015  # height of the marks above the plate's top face [m]


EDGE_SEGMENTS = 72


#: Two snapshot candidates show the same picture when neither hand nor the object moved more
#: than SAME_PICTURE_M [m] and neither mark (ZMP, CoM) more than SAME_MARKS_M [m] between them.
SAME_PICTURE_M = 0.005


SAME_MARKS_M = 0.02


@dataclass(frozen=True)
class CameraView:
    """A free camera aimed at ``lookat`` [m] from ``distance`` [m], ``azimuth``/``elevation`` [deg]."""

    lookat: tuple[float, float, float] = (0.25, 0.0, 0.45)
    distance: float = 1.75
    azimuth: float = 100.0  # from the robot's right, a little ahead: the plate's front edge shows under the arms
    elevation: float = -26.0

    def mjv_camera(self) -> mujoco.MjvCamera:
        camera = mujoco.MjvCamera()
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = self.lookat
        camera.distance, camera.azimuth, camera.elevation = self.distance, self.azimuth, self.elevation
        return camera


@dataclass(frozen=True)
class SupportMarks:
    """What the robot stands on, as the pictures draw it: the plate, or the soles' hull on the floor.

    The marks are points (x, y) of the robot's base frame [m] on the support plane, which moves
    with :attr:`body`: the loose plate (``kind`` plate; the base frame's origin is the centre of
    its bottom face, the marks lie on its top face) or, for a robot on its own feet (``kind``
    feet), the robot's base, the soles' plane :attr:`plane_z` below it (the region's ``floor_z``).

    Attributes:
        kind: ``plate`` or ``feet``.
        body: the body whose pose carries the base frame (plate, or the robot's base).
        plane_z: height of the support plane in :attr:`body`'s frame [m].
        region: the support region in the base frame (the plate's disk, or the soles' hull).
    """

    kind: str
    body: int
    plane_z: float
    region: SupportRegion

    @classmethod
    def of(cls, model: mujoco.MjModel, layout: RobotLayout) -> SupportMarks:
        """The support of a compiled plant ``model`` whose robot is ``layout``."""
        if layout.support.kind == "feet":
            base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, layout.base)
            free = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, BASE_FREE)
            if base < 0 or free < 0 or layout.support.floor_z is None:
                raise RunFolderError(f"scene has no free base '{layout.base}' (free joint '{BASE_FREE}') "
                                     "for a robot on its feet")
            return cls("feet", base, float(layout.support.floor_z), layout.support)
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "plate_free")
        disk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "plate_disk")
        if joint < 0 or disk < 0:
            raise RunFolderError("scene has no loose plate (free joint 'plate_free', geom 'plate_disk')")
        radius = float(model.geom_size[disk, 0])
        return cls("plate", int(model.jnt_bodyid[joint]), float(model.geom_size[disk, 1]),
                   SupportRegion("plate", radius, None, None))

    @property
    def label(self) -> str:
        """The boundary's name in legends."""
        return "soles' hull" if self.kind == "feet" else "plate edge"

    @property
    def joint(self) -> str:
        """The free joint that carries :attr:`body`."""
        return BASE_FREE if self.kind == "feet" else "plate_free"

    def boundary(self) -> NDArray[np.float64]:
        """The region's boundary as a closed line of (x, y) points, base frame [m]."""
        if self.region.polygon is None:
            assert self.region.radius is not None
            a = np.linspace(0.0, 2 * math.pi, EDGE_SEGMENTS + 1)
            return self.region.radius * np.column_stack([np.cos(a), np.sin(a)])
        return np.vstack([self.region.polygon, self.region.polygon[:1]])

    def margins(self, points: NDArray[Any]) -> NDArray[np.float64]:
        """Distance of each (x, y) row inside the boundary [m] (negative outside, NaN for NaN)."""
        pts = np.asarray(points, dtype=float)[:, :2]
        out = np.full(len(pts), np.nan)
        ok = np.isfinite(pts).all(axis=1)
        out[ok] = support_margins(self.region, pts[ok])
        return out

    def point(self, data: mujoco.MjData, x: float, y: float) -> NDArray[np.float64]:
        """World position of the point (x, y) of the robot's base frame on the support plane [m],
        :data:`MARKER_LIFT` above it, following the pose of :attr:`body` in ``data``."""
        rotation = data.xmat[self.body].reshape(3, 3)
        return data.xpos[self.body] + rotation @ np.array([x, y, self.plane_z + MARKER_LIFT])


def legend(support: SupportMarks) -> tuple[str, str]:
    """The video's key to the marks (two columns of MuJoCo's overlay text)."""
    return "red\nblack\nyellow", f"measured ZMP\nrobot CoM\n{support.label}"


def draw_marks(scene: mujoco.MjvScene, data: mujoco.MjData, support: SupportMarks,
               zmp: NDArray[Any], com: NDArray[Any]) -> None:
    """Append the support boundary, the ZMP (x, y) and the robot CoM (x, y) [m, base frame] to ``scene``."""
    edge = [support.point(data, float(x), float(y)) for x, y in support.boundary()]
    for a, b in zip(edge[:-1], edge[1:]):
        _add_geom(scene, mujoco.mjtGeom.mjGEOM_LINE, EDGE_RGBA, a, b, width=3.0)
    # the ZMP a hair above the CoM: where they coincide, the ZMP shows
    for point, rgba, lift in ((com, COM_RGBA, 0.0), (zmp, ZMP_RGBA, 0.0005)):
        if np.isfinite(point[:2]).all():
            centre = support.point(data, float(point[0]), float(point[1])) + np.array([0.0, 0.0, lift])
            _add_geom(scene, mujoco.mjtGeom.mjGEOM_CYLINDER, rgba, centre, centre + [0.0, 0.0, 0.001],
                      width=MARKER_RADIUS)


def _add_geom(scene: mujoco.MjvScene, kind: mujoco.mjtGeom, rgba: tuple[float, ...], a: NDArray[np.float64],
              b: NDArray[np.float64], width: float) -> None:
    if scene.ngeom >= scene.maxgeom:
        return
    geom = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(geom, kind, np.zeros(3), np.zeros(3), np.eye(3).ravel(), np.asarray(rgba, np.float32))
    mujoco.mjv_connector(geom, kind, width, np.asarray(a, float), np.asarray(b, float))
    geom.category = mujoco.mjtCatBit.mjCAT_DECOR
    geom.segid = scene.ngeom  # as mjv_updateScene numbers its geoms: a segmentation render shows the marks
    scene.ngeom += 1


class Replay:
    """A run folder's plant, put into the state of any logged tick.

    Args:
        run_dir: A run folder holding ``scene.xml`` and ``log.npz``.
    """

    def __init__(self, run_dir: str | Path) -> None:
        self.run_dir = Path(run_dir)
        scene_path, log_path = self.run_dir / SCENE_FILE, self.run_dir / LOG_FILE
        for path in (scene_path, log_path):
            if not path.is_file():
                raise RunFolderError(f"{self.run_dir}: not a run folder (no {path.name})")
        try:
            self.model = mujoco.MjModel.from_xml_string(scene_path.read_text(encoding="utf-8"))
        except ValueError as err:
            raise RunFolderError(f"{scene_path}: MuJoCo could not load the scene: "
                                 f"{' '.join(str(err).split())}") from None
        try:
            with np.load(log_path, allow_pickle=False) as npz:
                missing = [c for c in REPLAY_CHANNELS if c not in npz.files and c not in OPTIONAL_CHANNELS]
                if missing:
                    raise RunFolderError(f"{log_path}: log lacks the channel '{missing[0]}'")
                self.log: dict[str, NDArray[Any]] = {c: npz[c] for c in REPLAY_CHANNELS if c in npz.files}
        except (OSError, ValueError, zipfile.BadZipFile) as err:
            raise RunFolderError(f"{log_path}: cannot read the log: {err}") from None
        if len(self.log["t"]) == 0:
            raise RunFolderError(f"{log_path}: the log is empty")
        self.data = mujoco.MjData(self.model)
        layout = run_layout(self.run_dir)
        self.qpos_idx = actuated_indices(self.model, layout.joint_names)[0]
        try:
            #: what the robot stands on (the plate, or its soles on the floor)
            self.support = SupportMarks.of(self.model, layout)
        except RunFolderError as err:
            raise RunFolderError(f"{scene_path}: {err}") from None
        #: the robot (its mapping: names, support)
        self.layout = layout
        #: each sole's bottom corners (x, y) in the base frame [m] (none on a plate)
        self.soles: tuple[NDArray[np.float64], ...] = ()
        if self.support.kind == "feet" and layout.built is not None:
            self.soles = tuple(c[:, :2] for c in feet_layout(layout.built).corners)
        # the logged plate_pos/plate_quat are the support body's pose: the plate, or a standing robot's base
        self.plate_adr = self._free_joint_adr(self.support.joint)
        self.object_adr = self._free_joint_adr("object_free")
        self.object_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "object")
        try:
            self.finger_adr = finger_qpos_addresses(self.model)
        except ModelError as err:
            raise RunFolderError(f"{scene_path}: {err}") from None
        self.phases = [str(p) for p in np.atleast_1d(self.log["phases"])]
        if self.support.kind == "plate" and layout.lift == 0.0:  # a base housing sitting on the marks
            base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, layout.base)
            self.model.geom_rgba[self.model.geom_bodyid == base, 3] = BASE_ALPHA

    def _free_joint_adr(self, name: str) -> int:
        joint = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_JOINT, name)
        return int(self.model.jnt_qposadr[joint]) if joint >= 0 else -1

    @property
    def ticks(self) -> int:
        return len(self.log["t"])

    @property
    def duration(self) -> float:
        """Logged time span [s]."""
        return float(self.log["t"][-1] - self.log["t"][0])

    def set_tick(self, i: int) -> None:
        """Put the plant into the state logged at tick ``i`` and update every body's pose."""
        log, qpos = self.log, self.data.qpos
        qpos[self.qpos_idx] = log["q"][i]
        qpos[self.plate_adr:self.plate_adr + 3] = log["plate_pos"][i]
        qpos[self.plate_adr + 3:self.plate_adr + 7] = _unit(log["plate_quat"][i])
        if self.object_adr >= 0 and "object_pos" in log and np.isfinite(log["object_pos"][i]).all():
            qpos[self.object_adr:self.object_adr + 3] = log["object_pos"][i]
            qpos[self.object_adr + 3:self.object_adr + 7] = _unit(log["object_quat"][i])
        if len(self.finger_adr) and "finger_q" in log and np.isfinite(log["finger_q"][i]).all():
            qpos[self.finger_adr] = log["finger_q"][i]  # the gripper's jaws, as they stood
        self.data.time = float(log["t"][i])
        mujoco.mj_forward(self.model, self.data)

    def phase_at(self, i: int) -> str:
        k = int(self.log["phase"][i])
        return self.phases[k] if 0 <= k < len(self.phases) else f"phase {k}"

    def frame_ticks(self, fps: float) -> NDArray[np.int_]:
        """The logged tick nearest to every frame time 0, 1/fps, 2/fps, … of the run."""
        t = self.log["t"].astype(float)
        times = t[0] + np.arange(int(math.floor(self.duration * fps + 1e-9)) + 1) / fps
        idx = np.clip(np.searchsorted(t, times), 0, len(t) - 1)
        earlier = np.clip(idx - 1, 0, len(t) - 1)
        return np.where(np.abs(t[earlier] - times) <= np.abs(t[idx] - times), earlier, idx)


def _unit(quat: NDArray[Any]) -> NDArray[np.float64]:
    q = np.asarray(quat, dtype=float)
    norm = np.linalg.norm(q)
    return q / norm if norm > 0 else np.array([1.0, 0.0, 0.0, 0.0])


def _travel(log: dict[str, NDArray[Any]]) -> NDArray[np.float64]:
    """Distance travelled up to every tick by the hand that moved most, plus the object [m]."""
    palm = log["palm"].astype(float)
    step = np.max(np.linalg.norm(np.diff(palm, axis=0), axis=-1), axis=-1)
    if "object_pos" in log:
        step = step + np.nan_to_num(np.linalg.norm(np.diff(log["object_pos"].astype(float), axis=0), axis=-1))
    return np.concatenate([[0.0], np.cumsum(np.nan_to_num(step))])


def snapshot_ticks(replay: Replay, count: int = 6) -> list[tuple[int, str]]:
    """The ticks and captions of a Fig. 6-like strip of ``count`` snapshots.

    Candidates are the start, the end of every phase and the instant of the least ZMP margin
    (where the measured ZMP came nearest the support's boundary: the plate's edge or the soles'
    hull). Of two candidates that show the
    same picture (no hand and not the object moved over 5 mm, no mark over 2 cm) one goes: the
    later, if the earlier is the start; else the earlier, unless it is the ZMP instant. Then
    the strip is filled by halving the gap in which the hands and the object travelled
    farthest, or thinned by dropping the candidate nearest to its neighbours in time, until it
    holds ``count``.
    """
    log, n = replay.log, replay.ticks
    phase = log["phase"].astype(int)
    ends = [int(i) for i in np.flatnonzero(phase[1:] != phase[:-1])] + [n - 1]
    candidates: list[tuple[int, str]] = [(0, "start")]
    candidates += [(i, f"end of {replay.phase_at(i)}") for i in ends]
    margin = replay.support.margins(log["zmp_ft"])
    if np.isfinite(margin).any():
        k = int(np.nanargmin(margin))
        candidates.append((k, f"least ZMP margin, {margin[k] * 100:.1f} cm"))
    candidates.sort(key=lambda c: c[0])

    def same_picture(a: int, b: int) -> bool:
        body = float(np.max(np.linalg.norm(log["palm"][a] - log["palm"][b], axis=-1)))
        if "object_pos" in log and np.isfinite(log["object_pos"][[a, b]]).all():
            body = max(body, float(np.linalg.norm(log["object_pos"][a] - log["object_pos"][b])))
        marks = np.nan_to_num(np.r_[log["zmp_ft"][a] - log["zmp_ft"][b], log["com"][a, :2] - log["com"][b, :2]])
        return body < SAME_PICTURE_M and float(np.max(np.abs(marks))) < SAME_MARKS_M

    kept: list[tuple[int, str]] = []
    for tick, caption in candidates:
        if kept and tick == kept[-1][0]:
            continue
        if kept and same_picture(kept[-1][0], tick):
            if kept[-1][1] == "start":
                continue  # nothing moved yet: the start says it
            if not kept[-1][1].startswith("least"):
                kept.pop()  # a phase that only held still: its end says it
        kept.append((tick, caption))
    travel = _travel(log)
    while len(kept) < count:
        gaps = [(travel[kept[j + 1][0]] - travel[kept[j][0]], j) for j in range(len(kept) - 1)]
        if not gaps or max(gaps)[0] <= 0:
            break
        _, j = max(gaps)
        a, b = kept[j][0], kept[j + 1][0]
        mid = int(np.clip(np.searchsorted(travel, (travel[a] + travel[b]) / 2), a + 1, b - 1))
        if not a < mid < b:
            break
        kept.insert(j + 1, (mid, replay.phase_at(mid)))
    while len(kept) > count:
        spacing = [kept[j + 1][0] - kept[j - 1][0] for j in range(1, len(kept) - 1)]
        kept.pop(1 + int(np.argmin(spacing)))
    return kept
