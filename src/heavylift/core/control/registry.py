"""The registry of controllers, by their ``controller.kind``: the one list the run's factory builds
from and the scenario's ``controller.kind`` values (and each kind's ``controller.KIND`` settings
section) are read from.

An entry is a class with the :class:`~heavylift.core.control.protocol.Controller` members, a class
attribute ``kind``, ``settings_class`` (the frozen dataclass of its ``controller.KIND.*`` keys, or None)
and a classmethod ``build(parts, settings, context)`` (:class:`~heavylift.core.control.protocol.ControllerParts`,
an instance of ``settings_class`` or None, :class:`~heavylift.core.control.protocol.RunContext`). A new
controller: its class in one file, one entry below (docs/extending.md).
"""

from __future__ import annotations

from typing import Any

from heavylift.core.control.qp.controller import QpController
from heavylift.core.control.whole_body import WholeBodyController

#: Every controller kind: eq. 8 (``jt``, the paper's, the default) first.
CONTROLLERS: dict[str, Any] = {cls.kind: cls for cls in (WholeBodyController, QpController)}

#: The default ``controller.kind``: the first entry.
DEFAULT_CONTROLLER = next(iter(CONTROLLERS))


def controller_kinds() -> tuple[str, ...]:
    """The registered kinds, in registry order (read when asked: a kind registered later counts)."""
    return tuple(CONTROLLERS)


def summary_keys() -> tuple[str, ...]:
    """The controller keys of a run's summary, every registered kind's (:attr:`summary_keys`), in order:
    a run fills its own controller's and leaves the others' null."""
    keys: dict[str, None] = {}
    for cls in CONTROLLERS.values():
        keys.update(dict.fromkeys(getattr(cls, "summary_keys", ())))
    return tuple(keys)
