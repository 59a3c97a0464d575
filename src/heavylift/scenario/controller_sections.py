"""The sections of ``controller.KIND``: each registered controller's own settings, derived from its
``settings_class`` (:data:`heavylift.core.control.registry.CONTROLLERS`), the one place of its keys,
their defaults and their ranges (:mod:`heavylift.core.control.settings`).

``controller.qp.*`` are the QP's (:class:`~heavylift.core.control.qp.controller.QpSettings`). The keys
were flat before (``controller.qp_effort_weight``): :func:`nest_flat_keys` still reads those, with
one deprecation line naming the file and the new key.
"""

from __future__ import annotations

import dataclasses
import math
import sys
from typing import Any

from heavylift.core.control.qp.controller import QP_SOLVERS as QP_SOLVERS
from heavylift.core.control.registry import CONTROLLERS
from heavylift.core.control.settings import RULE
from heavylift.exceptions import ConfigError
from heavylift.scenario.fields import Field, between, leaf, number, up_to, vector


def _leaf_of(f: dataclasses.Field[Any]) -> Field | None:
    """The scenario leaf of a setting (its default and rule), or None for a field that is no key."""
    default = f.default if f.default is not dataclasses.MISSING else f.default_factory()  # type: ignore[operator]
    kind, *args = f.metadata.get(RULE, ("any",))
    if kind == "not_a_key":
        return None
    if kind == "between":
        return between(default, *args)
    if kind == "up_to":
        return up_to(default, *args)
    if kind == "share":
        return number(default, lambda v: 0 < v <= 1, "in (0, 1]")
    if kind == "count":
        lo, hi = args
        return Field(default, int, lambda v: lo <= v <= hi, f"in [{lo}, {hi}]")
    if kind == "one_of":
        choices, wording = args
        return Field(default, str, lambda v: v in choices, wording or f"one of {', '.join(choices)}")
    if kind == "vector":
        lo, hi = args
        return vector(list(default), len(default), lambda v: min(v) >= lo and max(v) <= hi,
                      f"all in [{lo:g}, {hi:g}]")
    if isinstance(default, (bool, str)):
        return Field(default, type(default))
    if isinstance(default, int):
        return Field(default, int)
    if isinstance(default, (tuple, list)):
        return vector(list(default), len(default))
    return number(default, math.isfinite, "a finite number")


_SECTIONS: dict[type, type] = {}


def section_of(settings_class: type) -> type:
    """The scenario section of a controller's ``settings_class``: a frozen dataclass with one
    leaf per key (default and range from the settings class) and a ``settings`` property that
    gives the settings back (a field that is no key keeps the settings class's default)."""
    if settings_class not in _SECTIONS:
        leaves = [(f, _leaf_of(f)) for f in dataclasses.fields(settings_class)]
        keys = [f.name for f, spec in leaves if spec is not None]

        def settings(self: Any) -> Any:
            return settings_class(**{name: getattr(self, name) for name in keys})

        name = f"{settings_class.__name__}Section"
        section = dataclasses.make_dataclass(
            name, [(f.name, Any, leaf(spec)) for f, spec in leaves if spec is not None],
            frozen=True, namespace={"settings": property(settings), "__module__": __name__,
                                    "__doc__": f"The scenario keys of :class:`{settings_class.__qualname__}`."})
        globals()[name] = _SECTIONS[settings_class] = section  # found by name when pickled (workers)
    return _SECTIONS[settings_class]


def controller_sections() -> dict[str, type]:
    """The section of each registered controller that has settings, by its kind (read when asked)."""
    return {kind: section_of(cls.settings_class) for kind, cls in CONTROLLERS.items()
            if getattr(cls, "settings_class", None) is not None}


#: The sections of the controllers registered when the scenario schema was built (its fields).
CONTROLLER_SECTIONS: dict[str, type] = controller_sections()
QpSection = CONTROLLER_SECTIONS["qp"]


def nest_flat_keys(where: str, section: dict[str, Any], prefix: str, said: set[tuple[str, str]]) -> dict[str, Any]:
    """``section`` (a ``controller`` mapping) with its old flat keys (``qp_effort_weight``) moved
    into their kind's section (``qp: {effort_weight: ...}``), and one deprecation line per source
    (``where``) naming the new keys; ``said`` holds the lines already written in this process."""
    moved: list[tuple[str, str]] = []
    out = dict(section)
    for key in section:
        kind, _, name = key.partition("_")
        fields = controller_sections().get(kind)
        if fields is None or name not in {f.name for f in dataclasses.fields(fields)}:
            continue
        nested = out.get(kind)
        if nested is None:
            nested = out[kind] = {}
        elif not isinstance(nested, dict) or name in nested:
            raise ConfigError(f"{where}: {prefix}{key} and {prefix}{kind}.{name} are both given: keep "
                              f"{prefix}{kind}.{name}")
        else:
            nested = out[kind] = dict(nested)
        nested[name] = out.pop(key)
        moved.append((key, f"{kind}.{name}"))
    if moved and (where, prefix) not in said:
        said.add((where, prefix))
        keys = ", ".join(f"{prefix}{old} → {prefix}{new}" for old, new in moved)
        print(f"heavylift: {where}: deprecated flat key{'s' if len(moved) > 1 else ''} ({keys}): "
              f"write the nested form", file=sys.stderr)
    return out
