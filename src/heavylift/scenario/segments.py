"""The entries of a scenario's task list, typed: a :class:`TaskSpec` per segment (and its
:class:`CircleSpec`), built once by :mod:`heavylift.scenario.load` from the validated YAML.

The rest of the code reads their attributes (``task.move``, ``task.circle.period``). Each keeps the
keys it was written with, in their order, so :meth:`TaskSpec.to_dict` gives back the mapping the
file held (what a run folder's ``config.yaml`` records); a field changed later
(``dataclasses.replace``) is written too.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

#: The keys of a task segment (``tasks[i]``) and of its circle.
SEGMENT_KEYS = {"phase", "left", "right", "frame", "move", "hold", "raise", "circle", "feedforward", "grip"}
CIRCLE_KEYS = ("x", "z", "diameter", "period", "turns", "y")
#: Values of a task segment's ``grip`` key: the gripper command from the segment's start on.
GRIP_COMMANDS = ("open", "close")

#: The YAML key of each attribute whose name differs (``raise`` is a Python keyword).
_KEY_OF = {"raise_": "raise"}


def _written(entry: Any) -> dict[str, Any]:
    """``entry`` as YAML data: its written keys in their order, then any other field off its default."""
    by_key = {_KEY_OF.get(f.name, f.name): f for f in dataclasses.fields(entry) if f.name != "keys"}
    order = [k for k in entry.keys if k in by_key] + [k for k in by_key if k not in entry.keys]
    out: dict[str, Any] = {}
    for key in order:
        f = by_key[key]
        value = getattr(entry, f.name)
        if key not in entry.keys and value == f.default:
            continue
        if value is None:
            continue
        if isinstance(value, tuple):
            value = list(value)
        elif dataclasses.is_dataclass(value):
            value = value.to_dict()  # type: ignore[union-attr]
        out[key] = value
    return out


@dataclass(frozen=True)
class CircleSpec:
    """A segment's circle (Sec. 4.2): centre ``x``, ``z`` [m], ``diameter`` [m], ``period`` [s] a
    turn, ``turns``, the palms' ``y`` [m] (±) and a ``ramp`` [s] in and out of it."""

    x: float
    z: float
    diameter: float
    period: float
    turns: float
    y: float
    ramp: float = 0.0
    keys: tuple[str, ...] = field(default=(), compare=False, repr=False)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> CircleSpec:
        """From a validated mapping holding every key of :data:`CIRCLE_KEYS` (``ramp`` optional)."""
        return cls(**{k: data[k] for k in CIRCLE_KEYS}, ramp=data.get("ramp", 0.0), keys=tuple(data))

    def to_dict(self) -> dict[str, Any]:
        return _written(self)


@dataclass(frozen=True)
class TaskSpec:
    """One task segment (:class:`heavylift.core.planning.sequencer.Segment` before the frames are resolved).

    ``left``/``right``: palm targets [m] (None: stay), in ``frame`` (``world`` or ``object``: from
    the box centre); ``raise_`` (the ``raise`` key): a lift [m] added to both; ``move``: the time to
    reach them [s]; ``hold`` [s]; ``circle``; ``feedforward``: eq. 8's ε·g_obj from this segment on;
    ``grip``: a gripper command (:data:`GRIP_COMMANDS`) or None.
    """

    phase: str
    left: tuple[float, ...] | None = None
    right: tuple[float, ...] | None = None
    frame: str = "world"
    move: float = 0.0
    hold: float = 0.0
    raise_: float | None = None
    circle: CircleSpec | None = None
    feedforward: bool = False
    grip: str | None = None
    keys: tuple[str, ...] = field(default=(), compare=False, repr=False)

    @property
    def moves(self) -> bool:
        """Whether the segment sets new palm targets (left, right or raise)."""
        return self.left is not None or self.right is not None or self.raise_ is not None

    def target(self, side: str) -> tuple[float, ...] | None:
        """The ``left`` or ``right`` target [m] (None: not given)."""
        return self.left if side == "left" else self.right if side == "right" else None

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TaskSpec:
        """From a validated mapping (:func:`heavylift.scenario.load.load_scenario` checks it first)."""
        values: dict[str, Any] = {}
        for f in dataclasses.fields(cls):
            key = _KEY_OF.get(f.name, f.name)
            if f.name == "keys" or key not in data:
                continue
            value = data[key]
            if key == "circle":
                value = CircleSpec.from_dict(value)
            elif isinstance(value, list):
                value = tuple(value)
            values[f.name] = value
        return cls(**values, keys=tuple(data))

    def to_dict(self) -> dict[str, Any]:
        """The segment as YAML data: the mapping it was written as (with any later change)."""
        return _written(self)
