"""The task stack: a list of task objects, each giving its error and Jacobian (mink's style) and
its weight and priority (TSID's), which eq. 8 and the QP both consume row by row.

A :class:`TaskStack` lays its tasks' rows one after the other, in list order, and keeps one
error, one rate and one stacked Jacobian for them all, so that a control tick stays one product
``Jᵀ·(K·e − D·ė)`` (eq. 8) or ``Jᵀ·W·J`` (the QP) over the stack. Each tick :meth:`TaskStack.update`
forms ė's common part J·q̇ in one product and then asks every task, in order, to write its error
and finish its rate in its own rows (:meth:`~heavylift.core.tasks.palm.PalmTask.write`; the
model's two palm tasks together, :class:`~heavylift.core.tasks.palm.PalmPair`, the same operations
in one batch).

When the stack starts with the robot model's own tasks (left palm 6, right palm 6, CoM 3: the
rows of :attr:`heavylift.core.model.RobotModel.jacobian`, :data:`LAYOUT_SIZES`), their Jacobian is
the model's, not copied (exactly those three: the model's array itself); a task after them (a
trunk orientation, later a pelvis or a sole) adds its rows below. A task is any object with
``name``, ``size``, ``stiffness``, ``damping``, ``weight``, ``priority``, ``jacobian(robot)`` and
``write(robot, references, error, rate)`` (docs/extending.md, "Add a task").
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Sequence

import numpy as np
from numpy.typing import NDArray

from heavylift.core.tasks.com import ComTask as ComTask
from heavylift.core.tasks.palm import PalmPair
from heavylift.core.tasks.palm import PalmTask as PalmTask
from heavylift.core.tasks.posture import PostureTask as PostureTask
from heavylift.exceptions import ParameterError


CartesianTask = PalmTask | ComTask

#: Row sizes of the robot model's stacked Jacobian, in :attr:`TaskStack.LAYOUT` order.
LAYOUT_SIZES: tuple[tuple[str, int], ...] = (("left_palm", PalmTask.size), ("right_palm", PalmTask.size),
                                             ("com", ComTask.size))


def stacked_rows() -> tuple[int, dict[str, slice]]:
    """The robot model's stacked Jacobian's number of rows and each task's rows."""
    rows, start = {}, 0
    for name, size in LAYOUT_SIZES:
        rows[name] = slice(start, start + size)
        start += size
    return start, rows


@dataclass
class TaskReferences:
    """What the tasks track this tick, set by the controller before :meth:`TaskStack.update`.

    Attributes:
        targets: the hold frames' targets (:class:`heavylift.core.control.whole_body.HandTargets`).
        com_desired: the CoM reference x_d [m] (eqs. 1-7), or None (no CoM task this run).
    """

    targets: Any = None
    com_desired: NDArray[np.float64] | None = None


class TaskStack:
    """Tasks stacked in list order: their rows, gains, weights, error, rate and Jacobian.

    Args:
        tasks: the task objects (any of :data:`heavylift.core.tasks.registry.TASK_CLASSES` but the
            posture, which acts in joint space), names unique, priority 1 (the weighted level:
            neither controller solves a hierarchy yet).

    Attributes:
        tasks: the tasks, in row order.
        rows: each task's rows (``slice``) by task name.
        stiffness, damping: eq. 8's stacked gain diagonals.
        weights: each row's weight in a QP's cost (its task's ``weight``).
        size: the stack's number of rows.
        error, rate: this tick's e and ė of every row (:meth:`update`).
    """

    #: the row order of :attr:`heavylift.core.model.RobotModel.jacobian`
    LAYOUT: ClassVar[tuple[str, ...]] = ("left_palm", "right_palm", "com")

    def __init__(self, tasks: Sequence[Any]) -> None:
        names = tuple(task.name for task in tasks)
        if len(set(names)) != len(names):
            raise ParameterError(f"task names must be unique in a stack, got {names}")
        self.tasks = tuple(tasks)
        self.rows: dict[str, slice] = {}
        start = 0
        for task in tasks:
            if len(task.stiffness) != task.size or len(task.damping) != task.size:
                raise ParameterError(f"{task.name}: stiffness and damping need {task.size} values each")
            if task.priority != 1:
                raise ParameterError(f"{task.name}: priority {task.priority}: only the weighted level 1 is solved")
            self.rows[task.name] = slice(start, start + task.size)
            start += task.size
        self.size = start
        self.stiffness = np.concatenate([task.stiffness for task in tasks])
        self.damping = np.concatenate([task.damping for task in tasks])
        self.weights = np.concatenate([np.full(task.size, float(task.weight)) for task in tasks])
        self.error = np.zeros(self.size)
        self.rate = np.zeros(self.size)
        #: each task with the views of its error and rate rows, taken once
        self._views = tuple((task, self.error[self.rows[task.name]], self.rate[self.rows[task.name]])
                            for task in tasks)
        model_rows, _ = stacked_rows()
        #: the stack is exactly the model's rows (its Jacobian the model's array) / starts with them
        self.is_model_layout = names == self.LAYOUT
        self._model_prefix = names[:len(self.LAYOUT)] == self.LAYOUT
        self._own = tuple(self._views[len(self.LAYOUT):] if self._model_prefix else self._views)
        #: the model's two palm tasks written together (one batched product), the rest one by one
        self._pair = PalmPair(self.error, self.rate) if self._model_prefix else None
        self._each = self._views[2:] if self._pair is not None else self._views
        self._prefix_rows = model_rows if self._model_prefix else 0
        self._jacobian: NDArray[np.float64] | None = None

    def jacobian(self, robot: Any) -> NDArray[np.float64]:
        """The stacked Jacobian (size × n) at the model's current q: the model's own array when the
        stack is its layout, else a buffer filled task by task (the model's rows copied)."""
        if self.is_model_layout:
            model_jacobian: NDArray[np.float64] = robot.jacobian
            return model_jacobian
        if self._jacobian is None:
            self._jacobian = np.zeros((self.size, robot.num_joints))
        jac = self._jacobian
        if self._model_prefix:
            jac[:self._prefix_rows] = robot.jacobian
        for task, _, _ in self._own:
            jac[self.rows[task.name]] = task.jacobian(robot)
        return jac

    def update(self, robot: Any, references: TaskReferences, qdot: NDArray[np.float64]) -> NDArray[np.float64]:
        """This tick's :attr:`error` and :attr:`rate`: ė's J·q̇ in one product, then each task in
        order writes its error and finishes its rate; returns the stacked Jacobian."""
        jac = robot.jacobian if self.is_model_layout else self.jacobian(robot)
        np.dot(jac, qdot, out=self.rate)
        if self._pair is not None:  # the model's left and right palm: PalmTask.write on both at once
            self._pair.write(robot, references)
        for task, error, rate in self._each:
            task.write(robot, references, error, rate)
        return jac

    def position_rows(self, side: str) -> slice:
        """The position rows of the palm task of ``side``."""
        r = self.rows[f"{side}_palm"]
        return slice(r.start, r.start + 3)

    def rotation_rows(self, side: str) -> list[int]:
        """The orientation rows of the palm task of ``side``."""
        r = self.rows[f"{side}_palm"]
        return list(range(r.start + 3, r.stop))
