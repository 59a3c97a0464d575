"""A run folder's scenario, read back typed: the ``config.yaml`` a run wrote
(:func:`heavylift.studies.runs.run_to_folder`) is a complete scenario file, so it is read as one, by
:func:`heavylift.scenario.load.load_scenario`: every field checked, a :class:`Scenario` returned.
Render, report, export and load-eval read a run's robot and box from it, never a raw mapping.
"""

from __future__ import annotations

from pathlib import Path

from heavylift.core.model import layout_for
from heavylift.exceptions import RunFolderError
from heavylift.robots.layout import RobotLayout
from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import Scenario

#: The resolved scenario of a run, in its folder.
CONFIG_FILE = "config.yaml"


def run_config_path(folder: str | Path) -> Path:
    """Where a run folder keeps its resolved scenario."""
    return Path(folder) / CONFIG_FILE


def read_run_scenario(folder: str | Path) -> Scenario:
    """The scenario a run folder was run with (its ``config.yaml``, validated as a scenario file);
    a folder without one is a :class:`RunFolderError` naming it, a broken one a ``ConfigError``
    naming the file and key."""
    path = run_config_path(folder)
    if not path.is_file():
        raise RunFolderError(f"{folder}: not a run folder (needs {CONFIG_FILE})")
    return load_scenario(path)


def run_layout(folder: str | Path) -> RobotLayout:
    """The robot of a run folder, from its scenario (:func:`read_run_scenario`); the default robot
    where the folder has no ``config.yaml`` (folders written before ``robot.spec`` existed)."""
    if not run_config_path(folder).is_file():
        return layout_for()
    robot = read_run_scenario(folder).robot
    return layout_for(robot.spec, robot.model)
