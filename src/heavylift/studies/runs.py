"""Run folders: one closed-loop run written as log, resolved config, summary and plots.

The folder is built under a temporary name beside its destination and renamed into place at the
end, so an interrupted or failed run never leaves a half-written folder behind.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from heavylift.analysis.metrics import summarize, zmp_from_com_log
from heavylift.analysis.run_summary import RunSummary
from heavylift.core.model import nominal_robot_mass
from heavylift.io.outputs import (
    OutputError,
    check_output_dir,
    claimed,
    describe_os_error,
    make_staging,
    remove_quietly,
    replace_folder,
    staging_name,
)
from heavylift.reports.summary_rows import (  # noqa: F401  (the CLI's rows, re-exported here)
    CIRCLE_ROWS,
    LABEL_WIDTH,
    ROWS_BY_KIND,
    SUMMARY_ROWS,
    SummaryRow,
    scenario_kind,
    summary_table,
)
from heavylift.scenario.run_folder import CONFIG_FILE
from heavylift.scenario.schema import Scenario
from heavylift.sim.runner import RunResult, run_scenario

LOG_FILE = "log.npz"
SUMMARY_FILE = "summary.json"
SCENE_FILE = "scene.xml"


def controller_tag(config: Scenario) -> str:
    """``-KIND`` for a run whose controller is not the schema's default (``-qp``), else ``""``."""
    kind = config.controller.kind
    return "" if kind == Scenario().controller.kind else f"-{kind}"


def default_run_dir(config: Scenario) -> Path:
    """``runs/SCENARIO-PLANNER-seedN``, with the controller after the planner when it is not the
    default one (``runs/pickup-bpb-qp-seed0``), so a qp run does not replace the jt run."""
    return Path("runs") / f"{config.name}-{config.planner.kind}{controller_tag(config)}-seed{config.seed}"


def earlier_folder(path: Path) -> bool:
    """Whether ``path`` holds something (an earlier heavylift folder) that writing it will replace."""
    path = Path(path)
    try:
        return path.is_dir() and not path.is_symlink() and any(path.iterdir())
    except OSError:
        return False


def json_safe(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, Mapping):  # a dict, or a RunSummary (its keys, in summary.json's order)
        return {k: json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(v) for v in value]
    if isinstance(value, (np.floating, np.integer, np.bool_)):
        return json_safe(value.item())
    return value


def write_run(result: RunResult, out_dir: Path, plots: bool = True, video: bool = False) -> RunSummary:
    """Write ``result`` into ``out_dir`` atomically and return its summary.

    ``report.html`` is always written; ``video`` adds ``video.mp4`` and ``snapshots.png``
    (replayed from the log, see :mod:`heavylift.reports.render`).
    """
    out_dir = check_output_dir(out_dir, "run")
    summary = summarize(result)
    staging = staging_name(out_dir)
    try:
        make_staging(staging, out_dir)
        log = result.log.arrays()
        dt = result.config.simulation.timestep
        m_rob = nominal_robot_mass(result.config.robot.model, result.config.robot.spec)
        zmp_com = zmp_from_com_log(log, dt, m_rob).astype(np.float32)
        result.log.save(staging / LOG_FILE, extra={"zmp_com": zmp_com})
        (staging / CONFIG_FILE).write_text(yaml.safe_dump(result.config.to_dict(), sort_keys=False), encoding="utf-8")
        (staging / SCENE_FILE).write_text(result.scene.xml, encoding="utf-8")
        if plots:
            from heavylift.reports.run_plots import write_run_figures

            full = dict(log, zmp_com=zmp_com, phases=np.array(result.log.phases))
            write_run_figures(staging, full, result.config, summary)
            from heavylift.reports.load_plots import write_load_figures

            write_load_figures(staging, full, result.config)  # issue 19: the load's mass, CoM and palm shares
        (staging / SUMMARY_FILE).write_text(json.dumps(json_safe(summary), indent=2) + "\n", encoding="utf-8")
        if video:
            from heavylift.reports.render import render_run

            render_run(staging)
        from heavylift.reports.html import write_report

        write_report(staging, out_dir.name)  # named as it will be after the rename, not the staging name
        replace_folder(staging, out_dir, "run")
    except OSError as err:  # a full disk while writing: one line, and nothing left behind
        remove_quietly(staging)
        raise OutputError(f"{out_dir}: cannot write the run folder: {describe_os_error(err)} "
                          "(nothing was kept)") from None
    except BaseException:
        remove_quietly(staging)
        raise
    return summary


def run_to_folder(config: Scenario, out_dir: Path | None = None, progress: bool = False,
                  plots: bool = True, video: bool = False, realtime: bool = False) -> tuple[RunSummary, Path]:
    """Simulate ``config`` and write its run folder; returns (summary, folder). ``realtime``: pace
    the loop to the wall clock (:func:`heavylift.sim.runner.run_scenario`)."""
    from heavylift.scenario.bounds import run_folder_bytes

    out = Path(out_dir) if out_dir is not None else default_run_dir(config)
    check_output_dir(out, "run", need_bytes=run_folder_bytes(config, video=video))  # before the simulation
    if video:  # fail before the simulation, not after it
        from heavylift.reports.offscreen import check_offscreen_gl

        check_offscreen_gl()
    with claimed(out):  # a second run on the same folder is refused now, not silently replaced later
        result = run_scenario(config, progress=progress, realtime=realtime)
        return write_run(result, out, plots=plots, video=video), out
