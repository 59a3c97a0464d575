"""The registry of task kinds, by name: each one class in one file of :mod:`heavylift.core.tasks`
(mink's style: a task knows its error and its Jacobian; a controller adds it with its gains or
weight and priority). Eq. 8 and the QP stack a list of them (:class:`heavylift.core.tasks.stack.TaskStack`:
the palm and CoM tasks in the rows of the model's Jacobian, then any other) and add the posture
task in joint space.
"""

from __future__ import annotations

from typing import Any

from heavylift.core.tasks.com import ComTask
from heavylift.core.tasks.orientation import OrientationTask
from heavylift.core.tasks.palm import PalmTask
from heavylift.core.tasks.posture import PostureTask

#: Every task kind: a hold frame's pose (palm or forearm pad, 6 rows), the robot's CoM (3), a body's
#: orientation (3: the pelvis or the trunk), the joint posture (n, joint space).
TASK_CLASSES: dict[str, type[Any]] = {"palm": PalmTask, "com": ComTask, "orientation": OrientationTask,
                                      "posture": PostureTask}
