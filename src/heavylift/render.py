"""Replay a run folder's log in MuJoCo's offscreen renderer: a video and a Fig. 6 snapshot strip.

Nothing is simulated again. The plant is rebuilt from the run folder's ``scene.xml`` and, for
every rendered instant, put into the logged state: the 19 joints from ``q`` (the paper's order),
the loose plate from ``plate_pos``/``plate_quat``, the object from ``object_pos``/
``object_quat`` and, with grippers, the four finger joints from ``finger_q``;
:func:`mujoco.mj_forward` then places every body. On the plate's top face the frames show
the measured ZMP (``zmp_ft``, red), the robot CoM projected to the floor (``com``,
black) and the plate's edge, the support boundary (yellow).

``video.mp4``
    The whole run at :attr:`RenderSettings.fps` frames per second of simulated time, H.264.
``snapshots.png``
    Six snapshots like the paper's Fig. 6: the start, the end of every phase in which the hands
    moved, and the instant of the least ZMP margin (:func:`snapshot_ticks`).

Rendering is headless: an EGL context (``MUJOCO_GL=egl``, Debian's libegl1 and libgl1-mesa-dri)
or OSMesa (``MUJOCO_GL=osmesa``, libosmesa6). With ``MUJOCO_GL`` unset EGL is tried first and
OSMesa after it; without either :class:`~heavylift.exceptions.RenderError` names the packages.
"""

from __future__ import annotations

import ctypes.util
import importlib
import math
import os
import secrets
import sys
import zipfile
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any, Callable

import mujoco
import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ModelError, ParameterError, RenderError, RunFolderError
from heavylift.model import BASE_BODY, actuated_indices
from heavylift.scene import finger_qpos_addresses

VIDEO_FILE = "video.mp4"
SNAPSHOTS_FILE = "snapshots.png"
LOG_FILE = "log.npz"
SCENE_FILE = "scene.xml"

#: Log channels a replay reads (the rest of the log is never loaded).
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
#: The video's key to the marks (two columns of MuJoCo's overlay text).
LEGEND = ("red\nblack\nyellow", "measured ZMP\nrobot CoM\nplate edge")
#: Two snapshot candidates show the same picture when neither hand nor the object moved more
#: than SAME_PICTURE_M [m] and neither mark (ZMP, CoM) more than SAME_MARKS_M [m] between them.
SAME_PICTURE_M = 0.005
SAME_MARKS_M = 0.02

# EGL or OSMesa: the shared library to look for and the Debian packages that provide it.
GL_BACKENDS: dict[str, tuple[str, str]] = {
    "egl": ("EGL", "libegl1 and libgl1-mesa-dri"),
    "osmesa": ("OSMesa", "libosmesa6"),
}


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
class RenderSettings:
    """What to render and how large.

    The defaults keep a 40 s pick-up under two minutes on two shared cores with Mesa's
    software renderer (see the README for the measured time): the video's frames go without
    shadows and anti-aliasing, the six snapshots get both. Sizes are in pixels and must fit
    the scene's offscreen buffer (1280 x 720); the video's are multiples of 16 (H.264 blocks).
    """

    width: int = 640
    height: int = 368
    fps: float = 30.0
    snapshot_width: int = 440
    snapshot_height: int = 440
    snapshot_count: int = 6
    video_camera: CameraView = CameraView()
    snapshot_camera: CameraView = CameraView(lookat=(0.24, 0.0, 0.44), distance=1.85, elevation=-28.0)
    video_shadows: bool = False
    snapshot_shadows: bool = True
    #: Multisample anti-aliasing: 4 samples cost a software-rendered frame 2.3 times its CPU time.
    video_samples: int = 0
    snapshot_samples: int = 4

    def __post_init__(self) -> None:
        if self.width % 16 or self.height % 16 or self.width <= 0 or self.height <= 0:
            raise ParameterError(f"video size must be positive multiples of 16 pixels, got {self.width}x{self.height}")
        if not 0 < self.fps <= 240:
            raise ParameterError(f"fps must be in (0, 240] frames per simulated second, got {self.fps}")
        if self.snapshot_count < 1:
            raise ParameterError(f"snapshot_count must be >= 1, got {self.snapshot_count}")


# --------------------------------------------------------------------------- the logged state


def _find_library(name: str) -> str | None:
    return ctypes.util.find_library(name)


@dataclass(frozen=True)
class Plate:
    """The loose base plate of a compiled scene: its body, radius [m] and thickness [m]."""

    body: int
    radius: float
    thickness: float

    @classmethod
    def of(cls, model: mujoco.MjModel) -> Plate:
        joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, "plate_free")
        disk = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "plate_disk")
        if joint < 0 or disk < 0:
            raise RunFolderError("scene has no loose plate (free joint 'plate_free', geom 'plate_disk')")
        return cls(int(model.jnt_bodyid[joint]), float(model.geom_size[disk, 0]), 2.0 * float(model.geom_size[disk, 1]))

    def point(self, data: mujoco.MjData, x: float, y: float) -> NDArray[np.float64]:
        """World position of the point (x, y) of the robot's base frame, on the plate's top face [m].

        The robot's frame has its origin at the centre of the plate's bottom face and moves
        with the plate, so the point follows the plate's pose in ``data``.
        """
        rotation = data.xmat[self.body].reshape(3, 3)
        return data.xpos[self.body] + rotation @ np.array([x, y, self.thickness / 2 + MARKER_LIFT])


def draw_marks(scene: mujoco.MjvScene, data: mujoco.MjData, plate: Plate,
               zmp: NDArray[Any], com: NDArray[Any]) -> None:
    """Append the plate edge, the ZMP (x, y) and the robot CoM (x, y) [m, base frame] to ``scene``."""
    edge = [plate.point(data, plate.radius * math.cos(a), plate.radius * math.sin(a))
            for a in np.linspace(0.0, 2 * math.pi, EDGE_SEGMENTS + 1)]
    for a, b in zip(edge[:-1], edge[1:]):
        _add_geom(scene, mujoco.mjtGeom.mjGEOM_LINE, EDGE_RGBA, a, b, width=3.0)
    # the ZMP a hair above the CoM: where they coincide, the ZMP shows
    for point, rgba, lift in ((com, COM_RGBA, 0.0), (zmp, ZMP_RGBA, 0.0005)):
        if np.isfinite(point[:2]).all():
            centre = plate.point(data, float(point[0]), float(point[1])) + np.array([0.0, 0.0, lift])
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
        self.qpos_idx = actuated_indices(self.model)[0]
        self.plate_adr = self._free_joint_adr("plate_free")
        self.object_adr = self._free_joint_adr("object_free")
        self.object_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "object")
        try:
            self.finger_adr = finger_qpos_addresses(self.model)
        except ModelError as err:
            raise RunFolderError(f"{scene_path}: {err}") from None
        try:
            self.plate = Plate.of(self.model)
        except RunFolderError as err:
            raise RunFolderError(f"{scene_path}: {err}") from None
        self.phases = [str(p) for p in np.atleast_1d(self.log["phases"])]
        base = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, BASE_BODY)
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
    (where the measured ZMP came nearest the plate's edge). Of two candidates that show the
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
    zmp = log["zmp_ft"].astype(float)
    margin = replay.plate.radius - np.hypot(zmp[:, 0], zmp[:, 1])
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


# --------------------------------------------------------------------------- GL and drawing


def open_gl_context(width: int, height: int) -> tuple[str, Any]:
    """A current offscreen OpenGL context: (backend name, MuJoCo GLContext).

    Honors ``MUJOCO_GL=egl`` or ``osmesa``; otherwise tries EGL, then OSMesa. PyOpenGL binds
    one platform per process, so once one backend was loaded the other cannot follow.
    """
    requested = os.environ.get("MUJOCO_GL", "").strip().lower()
    order = [requested] if requested in GL_BACKENDS else list(GL_BACKENDS)
    failures = []
    for backend in order:
        library, package = GL_BACKENDS[backend]
        bound = os.environ.get("PYOPENGL_PLATFORM", "").lower() if "OpenGL" in sys.modules else ""
        if _find_library(library) is None:
            failures.append(f"{backend}: lib{library} not found (Debian: {package})")
            continue
        if bound and bound != backend:
            failures.append(f"{backend}: PyOpenGL is already bound to {bound} in this process")
            continue
        try:
            module = importlib.import_module(f"mujoco.{backend}")
            context = module.GLContext(width, height)
            context.make_current()
            return backend, context
        except Exception as err:  # noqa: BLE001 - every backend failure is reported, then the next is tried
            text = " ".join(str(err).split()) or type(err).__name__
            failures.append(f"{backend}: {text[:160]} (Debian: {package})")
    raise RenderError(
        "no OpenGL backend for offscreen rendering (" + "; ".join(failures) + "): install Debian's "
        "libegl1 and libgl1-mesa-dri (MUJOCO_GL=egl) or libosmesa6 (MUJOCO_GL=osmesa)"
    )


def check_offscreen_gl() -> str:
    """Open and free a tiny offscreen context; returns the backend, or raises :class:`RenderError`."""
    backend, context = open_gl_context(16, 16)
    context.free()
    return backend


class OffscreenView:
    """Draws a replayed state with the ZMP, CoM and plate-edge marks, into RGB arrays."""

    def __init__(self, replay: Replay, max_width: int, max_height: int, samples: int = 4) -> None:
        model = replay.model
        if max_width > model.vis.global_.offwidth or max_height > model.vis.global_.offheight:
            raise ParameterError(f"image {max_width}x{max_height} is larger than the scene's offscreen buffer "
                              f"{model.vis.global_.offwidth}x{model.vis.global_.offheight}")
        self.replay = replay
        self.backend, self._gl = open_gl_context(max_width, max_height)
        model.vis.quality.offsamples = samples  # read once, when the render context is made
        try:
            self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        except Exception as err:  # noqa: BLE001
            self._gl.free()
            raise RenderError(f"{self.backend}: MuJoCo could not create its render context: {err}") from None
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=model.ngeom + EDGE_SEGMENTS + 16)
        self._option = mujoco.MjvOption()
        self._option.sitegroup[:] = 0  # sensor and palm sites are markers for code, not for the eye
        self._perturb = mujoco.MjvPerturb()

    def __enter__(self) -> OffscreenView:
        return self

    def __exit__(self, kind: type[BaseException] | None, err: BaseException | None, tb: TracebackType | None) -> None:
        self.close()

    def close(self) -> None:
        if self._gl is not None:
            self._gl.make_current()
            self._context.free()
            self._gl.free()
            self._gl = None

    def render(self, tick: int, camera: CameraView, width: int, height: int, caption: str = "",
               shadows: bool = True, legend: bool = False) -> NDArray[np.uint8]:
        """The picture of logged tick ``tick`` as an (height, width, 3) uint8 array.

        Shadows cost about three times the rest of a frame in Mesa's software renderer.
        """
        replay = self.replay
        replay.set_tick(tick)
        self._gl.make_current()
        cam = camera.mjv_camera()
        mujoco.mjv_updateScene(replay.model, replay.data, self._option, self._perturb, cam,
                               mujoco.mjtCatBit.mjCAT_ALL, self._scene)
        self._scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = shadows
        # the floor's mirror image of the robot doubles the cost and reads as a second robot
        self._scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = False
        draw_marks(self._scene, replay.data, replay.plate, replay.log["zmp_ft"][tick], replay.log["com"][tick])
        viewport = mujoco.MjrRect(0, 0, width, height)
        mujoco.mjr_render(viewport, self._scene, self._context)
        if caption:
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPLEFT, viewport,
                               caption, "", self._context)
        if legend:
            mujoco.mjr_overlay(mujoco.mjtFont.mjFONT_NORMAL, mujoco.mjtGridPos.mjGRID_TOPRIGHT, viewport,
                               LEGEND[0], LEGEND[1], self._context)
        image = np.empty((height, width, 3), dtype=np.uint8)
        mujoco.mjr_readPixels(image, None, viewport, self._context)
        return np.flipud(image)


# --------------------------------------------------------------------------- outputs


def _temporary(path: Path) -> Path:
    return path.with_name(f".{path.stem}.{os.getpid()}.{secrets.token_hex(4)}.tmp{path.suffix}")


def frame_caption(replay: Replay, tick: int) -> str:
    return f"t = {float(replay.log['t'][tick]):5.2f} s   {replay.phase_at(tick)}"


def write_video(view: OffscreenView, path: Path, settings: RenderSettings,
                progress: Callable[[int, int], None] | None = None) -> Path:
    """Encode the run at ``settings.fps`` into ``path`` (H.264 MP4), written under a temporary name first."""
    import imageio.v2 as imageio

    ticks = view.replay.frame_ticks(settings.fps)
    tmp = _temporary(path)
    try:
        writer = imageio.get_writer(
            tmp, format="FFMPEG", mode="I", fps=settings.fps, codec="libx264", pixelformat="yuv420p",
            quality=None, macro_block_size=16, ffmpeg_log_level="error",
            output_params=["-crf", "26", "-preset", "veryfast", "-movflags", "+faststart"],
        )
        with writer:
            for k, tick in enumerate(ticks):
                writer.append_data(view.render(int(tick), settings.video_camera, settings.width, settings.height,
                                               frame_caption(view.replay, int(tick)), settings.video_shadows,
                                               legend=True))
                if progress is not None:
                    progress(k + 1, len(ticks))
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_snapshots(view: OffscreenView, path: Path, settings: RenderSettings) -> Path:
    """The Fig. 6-like strip of :func:`snapshot_ticks`, captioned, with a legend of the marks."""
    from heavylift.reports.figures import save_atomically
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    picks = snapshot_ticks(view.replay, settings.snapshot_count)
    w, h = settings.snapshot_width, settings.snapshot_height
    dpi = 100
    font = w / 26  # [pt]: two caption lines fit over a panel at any panel size
    head, foot = 2.9 * font / 72, 2.2 * font / 72  # [in]
    fig = Figure(figsize=(len(picks) * w / dpi, h / dpi + head + foot), dpi=dpi, facecolor="white")
    height = h / dpi + head + foot
    for j, (tick, caption) in enumerate(picks):
        ax = fig.add_axes((j / len(picks), foot / height, 1 / len(picks), h / dpi / height))
        ax.imshow(view.render(tick, settings.snapshot_camera, w, h, shadows=settings.snapshot_shadows),
                  interpolation="antialiased")
        ax.set_axis_off()
        t = float(view.replay.log["t"][tick])
        ax.set_title(f"({chr(ord('a') + j)}) t = {t:.1f} s\n{caption}", fontsize=font, linespacing=1.1, pad=4)
    mark: dict[str, Any] = dict(marker="o", ls="none", markersize=font * 0.8)
    handles = [Line2D([], [], color=ZMP_RGBA[:3], label="measured ZMP (F/T sensor)", **mark),
               Line2D([], [], color=COM_RGBA[:3], label="robot CoM on the floor", **mark),
               Line2D([], [], color=EDGE_RGBA[:3], lw=3, label="plate edge (support boundary)")]
    fig.legend(handles=handles, loc="lower center", ncol=3, frameon=False, fontsize=font,
               borderaxespad=0.2, handletextpad=0.3, columnspacing=2.0)
    return save_atomically(fig, path)


def render_run(run_dir: str | Path, settings: RenderSettings | None = None, video: bool = True,
               snapshots: bool = True, progress: Callable[[int, int], None] | None = None) -> list[Path]:
    """Write ``video.mp4`` and/or ``snapshots.png`` into ``run_dir`` from its log; returns the paths.

    All or nothing: the image sizes and the folder's writability are checked before anything is
    drawn, both files are made under temporary names, and only when both are done are they
    renamed into place (a failure or a signal leaves the folder as it was).
    """
    from heavylift.outputs import remove_quietly, signals_held
    from heavylift.outputs import _probe_writable as probe_writable

    settings = settings or RenderSettings()
    replay = Replay(run_dir)
    buffer = (replay.model.vis.global_.offwidth, replay.model.vis.global_.offheight)
    sizes = ([(settings.snapshot_width, settings.snapshot_height)] if snapshots else []) + \
        ([(settings.width, settings.height)] if video else [])
    for width, height in sizes:
        if width > buffer[0] or height > buffer[1]:
            raise ParameterError(f"image {width}x{height} is larger than the scene's offscreen buffer "
                                 f"{buffer[0]}x{buffer[1]} (--width, --height)")
    why = probe_writable(replay.run_dir)
    if why is not None:
        raise RunFolderError(f"{replay.run_dir}: cannot write into the run folder: {why}")
    staged: list[tuple[Path, Path]] = []
    try:
        if snapshots:
            final = replay.run_dir / SNAPSHOTS_FILE
            staged.append((_temporary(final), final))
            with OffscreenView(replay, settings.snapshot_width, settings.snapshot_height,
                               settings.snapshot_samples) as view:
                write_snapshots(view, staged[-1][0], settings)
        if video:
            final = replay.run_dir / VIDEO_FILE
            staged.append((_temporary(final), final))
            with OffscreenView(replay, settings.width, settings.height, settings.video_samples) as view:
                write_video(view, staged[-1][0], settings, progress)
        with signals_held():
            for tmp, final in staged:
                os.replace(tmp, final)
    except OSError as err:
        for tmp, _ in staged:
            remove_quietly(tmp)
        from heavylift.outputs import describe_os_error

        raise RunFolderError(f"{replay.run_dir}: cannot write the render: {describe_os_error(err)} "
                             "(nothing was kept)") from None
    except BaseException:
        for tmp, _ in staged:
            remove_quietly(tmp)
        raise
    return [final for _, final in staged]
