"""The registry of add-on sensor screens, by name: ``safety.screens: [NAME, ...]`` in a scenario
runs each after the built-in encoder and F/T screens (:mod:`heavylift.core.safety.screens`), once a
tick, on the readings those passed to the controller.

A screen is a class with a ``kind`` (the fault kind it records; its ``description`` says what it
means), built with the controller (:class:`heavylift.core.control.protocol.Controller`: what it may
read, as the rest of the safety layer) and the control period [s], and a method ``check(tick, t, q,
qdot, wrench)`` that returns ``(source, cause)`` when it finds a fault, else None; a fault sends the
robot to the safe state like any other (:meth:`heavylift.core.safety.monitor.SafetyMonitor.fault`).
A new screen: its class in one file, one entry below (docs/extending.md).

The built-in screens keep their own module: they share state (the F/T history that tells a bias
step from a load arriving through the palms) that a screen of one concern would not.
"""

from __future__ import annotations

from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray


class Screen(Protocol):
    """An add-on sensor screen (see the module's docstring)."""

    kind: ClassVar[str]
    description: ClassVar[str]

    def __init__(self, controller: Any, dt: float) -> None: ...

    def check(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
              wrench: NDArray[np.float64]) -> tuple[str, str] | None:
        """``(source, cause)`` of a fault in this tick's readings, or None."""
        ...


#: Every add-on screen, by its ``safety.screens`` name (none shipped yet: the built-ins cover the
#: shipped sensors; tests/test_extending.py registers a toy one).
SCREENS: dict[str, type[Any]] = {}


def screen_names() -> tuple[str, ...]:
    """The registered names, as they are now."""
    return tuple(SCREENS)
