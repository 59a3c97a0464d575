"""Eq. 8's tasks as objects: each palm's spring-damper, the CoM's, and the joint posture spring.

A :class:`TaskStack` stacks the Cartesian tasks once, at construction, in the row order of the
robot model's stacked Jacobian (:attr:`heavylift.core.model.RobotModel.jacobian`: left palm 6, right
palm 6, CoM 3), so that a control tick stays one product ``Jᵀ·(K·e − D·ė)`` with the stacked
Jacobian. Each task knows its rows, its gains and their units; the controller writes its error
and rate into those rows.
"""

from __future__ import annotations

from typing import ClassVar, Sequence

import numpy as np

from heavylift.core.tasks.com import ComTask as ComTask
from heavylift.core.tasks.palm import PalmTask as PalmTask
from heavylift.core.tasks.posture import PostureTask as PostureTask
from heavylift.exceptions import ParameterError


CartesianTask = PalmTask | ComTask

#: Row sizes of the stacked Jacobian's tasks, in :attr:`TaskStack.LAYOUT` order.
LAYOUT_SIZES: tuple[tuple[str, int], ...] = (("left_palm", PalmTask.size), ("right_palm", PalmTask.size),
                                             ("com", ComTask.size))


def stacked_rows() -> tuple[int, dict[str, slice]]:
    """The stacked Jacobian's number of rows and each task's rows (the robot model's layout)."""
    rows, start = {}, 0
    for name, size in LAYOUT_SIZES:
        rows[name] = slice(start, start + size)
        start += size
    return start, rows


class TaskStack:
    """Cartesian tasks stacked once, in the rows of the robot model's stacked Jacobian.

    Args:
        tasks: the tasks in the Jacobian's row order.

    Attributes:
        rows: each task's rows (``slice``) by task name.
        stiffness, damping: the stacked gain diagonals.
        size: the stack's number of rows.
    """

    #: the row order of :attr:`heavylift.core.model.RobotModel.jacobian`
    LAYOUT: ClassVar[tuple[str, ...]] = ("left_palm", "right_palm", "com")

    def __init__(self, tasks: Sequence[CartesianTask]) -> None:
        names = tuple(task.name for task in tasks)
        if names != self.LAYOUT:
            raise ParameterError(f"tasks must be stacked as {self.LAYOUT} (the model's Jacobian rows), got {names}")
        self.tasks = tuple(tasks)
        self.rows: dict[str, slice] = {}
        start = 0
        for task in tasks:
            if len(task.stiffness) != task.size or len(task.damping) != task.size:
                raise ParameterError(f"{task.name}: stiffness and damping need {task.size} values each")
            self.rows[task.name] = slice(start, start + task.size)
            start += task.size
        self.size = start
        self.stiffness = np.concatenate([task.stiffness for task in tasks])
        self.damping = np.concatenate([task.damping for task in tasks])

    def position_rows(self, side: str) -> slice:
        """The position rows of the palm task of ``side``."""
        r = self.rows[f"{side}_palm"]
        return slice(r.start, r.start + 3)

    def rotation_rows(self, side: str) -> list[int]:
        """The orientation rows of the palm task of ``side``."""
        r = self.rows[f"{side}_palm"]
        return list(range(r.start + 3, r.stop))
