"""A run's per-tick log as one flat table: ``heavylift export RUN_DIR --format parquet|csv``.

One row per control tick, one column per element of every logged channel
(:data:`heavylift.io.runlog.CHANNELS`), named ``CHANNEL_ELEMENT``: the joint channels take the
model's joint names (``q_left_elbow``, ``tau_waist_pitch``: read from the run folder's
``scene.xml``, in the log's order), the others their axes (``palm_left_x``, ``ft_fz``,
``plate_quat_w``, ``finger_q_right_lower``; :data:`ELEMENT_LABELS`), and ``phase_name`` the
phase's name. Columns keep the log's types (float32 stays float32). Parquet files carry the
heavylift and MuJoCo versions in their metadata; CSV cells hold the shortest text that reads
back to the same float32 or float64.

:func:`log_table` is the in-memory form, a :class:`pyarrow.Table` (``.to_pandas()`` with
pandas installed). The file is written under a temporary name in the destination's folder and
renamed into place; an existing file is replaced only with ``force``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import HeavyliftError, RunFolderError
from heavylift.io.outputs import MARKER_FILE, check_path_text, write_via
from heavylift.io.results_table import versions
from heavylift.robots.spec import SIDES
from heavylift.scenario.run_folder import CONFIG_FILE

FORMATS = ("parquet", "csv")
LOG_FILE = "log.npz"
SCENE_FILE = "scene.xml"

#: Channels with one element per actuated joint: their columns take the model's joint names.
JOINT_CHANNELS = ("q", "qdot", "tau")

_SIDES = tuple(SIDES)  # left, right
_XYZ = ("x", "y", "z")
_QUAT = ("w", "x", "y", "z")

#: Labels of every element axis of a channel (a channel not listed numbers its elements).
ELEMENT_LABELS: dict[str, tuple[tuple[str, ...], ...]] = {
    "palm_target": (_SIDES, _XYZ),
    "palm": (_SIDES, _XYZ),
    "palm_model": (_SIDES, _XYZ),
    "com_target": (("x", "z"),),
    "com_desired": (_XYZ,),
    "com": (_XYZ,),
    "com_velocity": (_XYZ,),
    "ft": (("fx", "fy", "fz", "mx", "my", "mz"),),
    "zmp_ft": (("x", "y"),),
    "zmp_contact": (("x", "y"),),
    "zmp_com": (("x", "y"),),
    "plate_pos": (_XYZ,),
    "plate_quat": (_QUAT,),
    "object_pos": (_XYZ,),
    "object_quat": (_QUAT,),
    "finger_travel": (_SIDES,),
    "finger_q": (_SIDES, ("upper", "lower")),
    "squeeze": (("demand", "capacity", "applied"),),
}


def element_names(channel: str, shape: tuple[int, ...], joint_names: Sequence[str]) -> list[str]:
    """Column names of a channel whose tick has ``shape``: ``[channel]`` for a scalar."""
    if not shape:
        return [channel]
    if channel in JOINT_CHANNELS and len(shape) == 1 and shape[0] == len(joint_names):
        axes: tuple[Sequence[str], ...] = (tuple(joint_names),)
    else:
        labels = ELEMENT_LABELS.get(channel, ())
        fits = len(labels) == len(shape) and all(len(a) == n for a, n in zip(labels, shape))
        axes = labels if fits else tuple(tuple(str(k) for k in range(n)) for n in shape)
    return [channel + "_" + "_".join(axes[d][i] for d, i in enumerate(idx)) for idx in np.ndindex(*shape)]


def log_table(log: dict[str, NDArray[Any]], joint_names: Sequence[str]) -> Any:
    """The log as a :class:`pyarrow.Table`, one row per tick (see the module docstring)."""
    import pyarrow as pa

    n = len(log["t"])
    columns: dict[str, Any] = {}
    for name, arr in log.items():
        if arr.ndim == 0 or len(arr) != n or name == "phases":
            continue
        flat = arr.reshape(n, -1)
        for j, column in enumerate(element_names(name, arr.shape[1:], joint_names)):
            columns[column] = pa.array(np.ascontiguousarray(flat[:, j]))
        if name == "phase" and "phases" in log:
            names = np.array([str(p) for p in np.atleast_1d(log["phases"])] + [""])
            index = arr.astype(int)
            known = (index >= 0) & (index < len(names) - 1)
            columns["phase_name"] = pa.array(names[np.where(known, index, len(names) - 1)].tolist())
    meta = {k.encode(): v.encode() for k, v in versions().items()}
    return pa.table(columns).replace_schema_metadata(meta)


def run_joint_names(run_dir: Path) -> list[str]:
    """The names of the log's joints, in its order, from the run folder's ``scene.xml``."""
    import mujoco

    from heavylift.core.model import actuated_indices
    from heavylift.scenario.run_folder import run_layout

    path = run_dir / SCENE_FILE
    try:
        model = mujoco.MjModel.from_xml_string(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise RunFolderError(f"{path}: cannot read the run's scene: {' '.join(str(err).split())}") from None
    qpos = actuated_indices(model, run_layout(run_dir).joint_names)[0]
    hinge = {int(model.jnt_qposadr[j]): j for j in range(model.njnt)}
    return [str(model.joint(hinge[int(adr)]).name) for adr in qpos]


def check_run_folder(run_dir: Path) -> Path:
    """The path of a run folder's log; one clear line if the folder is not a run folder."""
    path = run_dir / LOG_FILE
    if not run_dir.is_dir() or not path.is_file() or not (run_dir / SCENE_FILE).is_file():
        raise RunFolderError(f"{run_dir}: not a run folder (needs {LOG_FILE} and {SCENE_FILE})")
    return path


#: What a run folder is made of: never an export's target.
RUN_FOLDER_FILES = (LOG_FILE, SCENE_FILE, CONFIG_FILE, "summary.json", "report.html", MARKER_FILE)


def run_folder_file(target: Path, run_dir: Path) -> str | None:
    """The name of the run folder's own file that ``target`` is (the same file, by any path), or None."""
    for name in RUN_FOLDER_FILES:
        own = run_dir / name
        try:
            if os.path.samefile(target, own):
                return name
        except OSError:  # either does not exist
            continue
    return None


def read_run_log(run_dir: Path) -> dict[str, NDArray[Any]]:
    """A run folder's ``log.npz``, with one clear line if it is not there or cannot be read."""
    import zipfile

    path = check_run_folder(run_dir)
    try:
        with np.load(path, allow_pickle=False) as npz:
            log = {name: npz[name] for name in npz.files}
    except (OSError, ValueError, zipfile.BadZipFile) as err:
        raise RunFolderError(f"{path}: cannot read the log: {err}") from None
    if "t" not in log:
        raise RunFolderError(f"{path}: the log lacks the 't' channel")
    return log


def export_log(run_dir: str | Path, fmt: str = "parquet", out: str | Path | None = None, force: bool = False) -> Path:
    """Write a run folder's log as one table file; returns its path.

    Args:
        run_dir: A run folder (``log.npz`` and ``scene.xml``).
        fmt: ``parquet`` or ``csv``.
        out: The file to write [default: ``RUN_DIR/log.parquet`` or ``RUN_DIR/log.csv``].
        force: Replace ``out`` if it exists (without, an existing file is an error).
    """
    run_dir = Path(run_dir)
    if fmt not in FORMATS:
        raise HeavyliftError(f"--format {fmt!r}: one of {', '.join(FORMATS)}")
    check_run_folder(run_dir)
    target = Path(out) if out is not None else run_dir / f"log.{fmt}"
    check_path_text("--out", target)
    if target.is_dir():
        raise HeavyliftError(f"--out {target}: is a folder; name the file to write")
    if target.exists() and not force:
        raise HeavyliftError(f"--out {target}: exists; pass --force to replace it")
    own = run_folder_file(target, run_dir)
    if own is not None:
        raise HeavyliftError(f"--out {target}: is the run folder's own {own} (even with --force, export never "
                             f"replaces what it reads); name a new file, e.g. --out {run_dir / f'log.{fmt}'}")
    if not target.parent.is_dir():
        raise HeavyliftError(f"--out {target}: no folder {target.parent}")
    table = log_table(read_run_log(run_dir), run_joint_names(run_dir))
    if fmt == "parquet":
        import pyarrow.parquet as pq

        def write(tmp: Path) -> None:
            pq.write_table(table, tmp)
    else:
        import pyarrow.csv as pcsv

        def write(tmp: Path) -> None:
            pcsv.write_csv(table, tmp)
    try:
        write_via(target, write)
    except OSError as err:
        raise HeavyliftError(f"--out {target}: cannot write: {err.strerror or err}") from None
    return target
