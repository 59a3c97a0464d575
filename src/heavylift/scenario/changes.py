"""Changes to a scenario: a dotted key of the schema and a typed value, applied by
:func:`heavylift.scenario.load.load_scenario` over a scenario file.

A program (a sweep, a chart, tuning) gives its changes as a mapping, ``{"object.mass": 25.0,
"tasks": [...]}``: typed values, no text. The command line's ``--set KEY=VALUE`` is the one place
text becomes a change: :func:`parse_set` reads it once, at the edge, into a :class:`Change` that
remembers the argument, so a mistake names it.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from heavylift.exceptions import ConfigError, excerpt
from heavylift.io.safe_yaml import load_yaml

#: Longest ``--set`` value [characters]: a value, not a document.
MAX_OVERRIDE_CHARS = 10_000

#: Longest an argument is quoted in a message [characters].
_SHOWN_CHARS = 80


@dataclass(frozen=True)
class Change:
    """One change: ``key`` (dotted, e.g. ``object.mass``) to ``value`` (YAML data: numbers, strings,
    booleans, lists, mappings). A command-line argument's change also names it: ``named`` prefixes a
    mistake in the value (``--set object.mass``), ``argument`` is the argument as given
    (``--set object.mass=25``), which names it when a rule across fields breaks after it. A
    program's change has neither: its messages name the key."""

    key: str
    value: Any
    named: str = ""
    argument: str = ""

    @property
    def path(self) -> list[str]:
        """The key's parts (``["object", "mass"]``)."""
        return self.key.split(".")

    @property
    def value_where(self) -> str | None:
        """What a mistake in the value is prefixed with (None: the message names the key alone)."""
        return self.named or None

    @property
    def step_where(self) -> str:
        """What names this change when a rule across fields breaks after it: the argument as given
        (cut at 80 characters), or the key."""
        text = self.argument or self.key
        return text if len(text) <= _SHOWN_CHARS else text[:_SHOWN_CHARS - 1] + "…"


#: What :func:`heavylift.scenario.load.load_scenario` takes as its changes: a mapping of dotted keys to
#: typed values, or a sequence of :class:`Change` (``--set`` text is parsed by :func:`parse_set`).
Changes = Mapping[str, Any] | Sequence[Change | str]


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``KEY=VALUE`` into the dotted key path and the YAML-typed value."""
    if "=" not in text:
        raise ConfigError(f"--set {excerpt(text)}: expected KEY=VALUE, e.g. object.mass=25")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"--set {excerpt(text)}: the key is empty")
    if len(key) > 200 or any(not part for part in key.split(".")):
        raise ConfigError(f"--set {excerpt(key)}: not a dotted key of the scenario schema (e.g. object.mass)")
    if len(raw) > MAX_OVERRIDE_CHARS:
        raise ConfigError(f"--set {key}: the value is longer than {MAX_OVERRIDE_CHARS} characters")
    value = load_yaml(raw, f"--set {key}") if raw.strip() else ""
    return key.split("."), value


def parse_set(text: str) -> Change:
    """One ``--set KEY=VALUE`` argument as a :class:`Change` (the value read as YAML, once)."""
    keys, value = parse_override(text)
    key = ".".join(keys)
    return Change(key, value, f"--set {key}", f"--set {text}")


def parse_sets(texts: Iterable[str]) -> tuple[Change, ...]:
    """Every ``--set`` argument of a command, in order (a later one wins)."""
    return tuple(parse_set(text) for text in texts)


def plain(value: Any) -> Any:
    """``value`` as YAML data: tuples as lists, NumPy scalars as Python numbers, mappings' keys as text."""
    if isinstance(value, (np.bool_,)):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    if isinstance(value, (list, tuple, np.ndarray)):
        return [plain(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): plain(v) for k, v in value.items()}
    return value


def as_changes(changes: Changes) -> tuple[Change, ...]:
    """``changes`` as :class:`Change` records, in order (a string entry is ``--set`` text)."""
    if isinstance(changes, Mapping):
        return tuple(Change(str(key), value) for key, value in changes.items())
    return tuple(parse_set(c) if isinstance(c, str) else c for c in changes)


def as_mapping(changes: Iterable[Change]) -> dict[str, Any]:
    """Changes as ``{dotted key: value}`` (a later change of a key wins)."""
    return {c.key: c.value for c in changes}
