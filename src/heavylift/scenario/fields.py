"""The leaves of the scenario schema: a :class:`Field` (default, type, range check and its wording),
the helpers that make the usual kinds (a number in a range, a vector, gains) and :func:`leaf`, which
makes one a field of a section dataclass of :mod:`heavylift.scenario.schema`."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

Check = Callable[[Any], bool]


@dataclass(frozen=True)
class Field:
    """One leaf of the schema: a default, the accepted type, a range check and its wording."""

    default: Any
    kind: type | tuple[type, ...]
    check: Check | None = None
    rule: str = ""
    length: int | None = None  # for fixed-length numeric lists


def number(default: float, check: Check | None = None, rule: str = "") -> Field:
    return Field(float(default), (int, float), check, rule)


def positive(default: float) -> Field:
    return number(default, lambda v: v > 0, "> 0")


def non_negative(default: float) -> Field:
    return number(default, lambda v: v >= 0, ">= 0")


def vector(default: list[float], length: int, check: Check | None = None, rule: str = "") -> Field:
    return Field([float(v) for v in default], list, check, rule, length)


def up_to(default: float, hi: float, unit: str = "") -> Field:
    """A number in (0, hi]: the upper bound is what a physical run can have (README, "Bounds")."""
    return number(default, lambda v: 0 < v <= hi, f"in (0, {hi:g}]{unit}")


def between(default: float, lo: float, hi: float, unit: str = "") -> Field:
    return number(default, lambda v: lo <= v <= hi, f"in [{lo:g}, {hi:g}]{unit}")


def gains(default: list[float], hi: float) -> Field:
    return vector(default, len(default), lambda v: min(v) >= 0 and max(v) <= hi, f"all in [0, {hi:g}]")


def leaf(spec: Field) -> Any:
    """A dataclass field of a scenario section: its default and its :class:`Field` (the one place of both)."""
    default = spec.default
    if isinstance(default, list):
        frozen = tuple(default)
        return dataclasses.field(default=frozen, metadata={SPEC: spec})
    return dataclasses.field(default=default, metadata={SPEC: spec})


#: The metadata key of a scenario field's :class:`Field`.
SPEC = "heavylift.schema"
