"""The rules of a controller's own settings, kept on its ``settings_class`` (the one place).

A controller registered with a ``settings_class`` (a frozen dataclass) gets a ``controller.KIND``
section in the scenario, one key per field (:mod:`heavylift.scenario.controller_sections` derives
it): the default is the field's, the accepted range the rule its metadata carries, written with
the helpers below. A field with no rule accepts any value of its default's type (a number: any
finite number); :func:`not_a_key` marks a field the run sets itself (no key).
"""

from __future__ import annotations

import dataclasses
from typing import Any

#: The metadata key of a setting's rule: a tuple (kind, arguments...).
RULE = "heavylift.setting_rule"


def _rule(default: Any, *rule: Any) -> Any:
    return dataclasses.field(default=default, metadata={RULE: rule})


def in_range(default: float, lo: float, hi: float, unit: str = "") -> Any:
    """A number in [lo, hi] (``unit`` as in the message, e.g. ``" 1/s²"``)."""
    return _rule(default, "between", lo, hi, unit)


def up_to(default: float, hi: float, unit: str = "") -> Any:
    """A number in (0, hi]."""
    return _rule(default, "up_to", hi, unit)


def share(default: float) -> Any:
    """A number in (0, 1]."""
    return _rule(default, "share")


def count_in(default: int, lo: int, hi: int) -> Any:
    """An integer in [lo, hi]."""
    return _rule(default, "count", lo, hi)


def one_of(default: str, choices: tuple[str, ...], wording: str = "") -> Any:
    """One of ``choices`` (``wording``: the message's, default ``one of a, b``)."""
    return _rule(default, "one_of", choices, wording)


def vector_in(default: tuple[float, ...], lo: float, hi: float) -> Any:
    """A fixed-length list of numbers, all in [lo, hi]."""
    return _rule(default, "vector", lo, hi)


def not_a_key(default: Any) -> Any:
    """A setting the run fills itself, not a scenario key."""
    return _rule(default, "not_a_key")
