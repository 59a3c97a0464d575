"""A sweep spec: the YAML file (scenario, base overrides, a grid or random ranges) and the points it
names, each a set of schema-checked overrides with a stable id."""

from __future__ import annotations

import difflib
import hashlib
import itertools
import json
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from heavylift.exceptions import ConfigError, HeavyliftError, excerpt
from heavylift.io.safe_yaml import read_yaml_file
from heavylift.scenario.changes import parse_override
from heavylift.scenario.load import load_scenario, shipped_scenarios
from heavylift.scenario.schema import SCHEMA, Field, Scenario

SPEC_KEYS = ("scenario", "base", "grid", "random")


RANDOM_KEYS = ("n", "seed", "ranges")


#: Keys a sweep may not set: filled in by the loader itself.
UNSWEEPABLE = ("source",)


#: Most points a sweep spec may name (grid product or random.n), and most worker processes.
MAX_POINTS = 100_000


class SweepError(HeavyliftError):
    """A sweep cannot start or go on (its output folder, its backend, a failed point)."""


def schema_leaves(schema: dict[str, Any] = SCHEMA, prefix: str = "") -> dict[str, Field]:
    """Every dotted key of the scenario schema and its field."""
    out: dict[str, Field] = {}
    for key, spec in schema.items():
        if isinstance(spec, dict):
            out.update(schema_leaves(spec, f"{prefix}{key}."))
        else:
            out[f"{prefix}{key}"] = spec
    return out


_LEAVES = schema_leaves()


def _check_key(where: str, key: Any) -> Field:
    if not isinstance(key, str) or key not in _LEAVES or key in UNSWEEPABLE:
        close = difflib.get_close_matches(str(key), [k for k in _LEAVES if k not in UNSWEEPABLE], n=1)
        hint = f" (did you mean '{close[0]}'?)" if close else " (see heavylift.scenario.schema.SCHEMA)"
        raise ConfigError(f"{where}: unknown key '{key}'{hint}")
    return _LEAVES[key]


def yaml_text(value: Any) -> str:
    """``value`` as YAML flow text that ``yaml.safe_load`` reads back as the same value (how a list
    is written into a results table's cell)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return ".nan"
        if math.isinf(value):
            return ".inf" if value > 0 else "-.inf"
        text = repr(value)
        # YAML 1.1 (PyYAML) reads '1e-05' as a string: its floats need a dot and a signed exponent
        mantissa, _, exponent = text.partition("e")
        if "." not in mantissa:
            mantissa += ".0"
        if exponent and exponent[0] not in "+-":
            exponent = "+" + exponent
        return f"{mantissa}e{exponent}" if exponent else mantissa
    if isinstance(value, str):
        return _yaml_string(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(yaml_text(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{json.dumps(str(k))}: {yaml_text(v)}" for k, v in value.items()) + "}"
    raise ConfigError(f"cannot write {excerpt(value)} as a scenario value")


def _yaml_string(text: str) -> str:
    # double-quoted, every character outside printable ASCII escaped, as YAML spells escapes
    out = []
    for char in text:
        code = ord(char)
        if char in '"\\':
            out.append("\\" + char)
        elif 0x20 <= code < 0x7F:
            out.append(char)
        elif code < 0x10000:
            out.append(f"\\u{code:04x}")
        else:
            out.append(f"\\U{code:08x}")
    return '"' + "".join(out) + '"'


def _lookup(config: Scenario, key: str) -> Any:
    """The resolved value of a dotted key, as YAML data (a list, not a tuple)."""
    value: Any = config.to_dict()
    for part in key.split("."):
        value = value[part]
    return value


def point_id(overrides: dict[str, Any]) -> str:
    """A stable name of a point: a hash of its resolved overrides (order does not matter)."""
    canonical = json.dumps(sorted([k, v] for k, v in overrides.items()), separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:16]


def table_text(value: Any) -> str:
    """How a value is written into a CSV cell (floats exactly, lists as YAML flow)."""
    if value is None:
        return ""
    if isinstance(value, str):
        return " ".join(value.splitlines())  # one row, one line: a torn last line is then exact to spot
    if isinstance(value, (bool, np.bool_)):
        return str(bool(value))
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return yaml_text(value)


@dataclass
class SweepPoint:
    """One run of a sweep: its place in the spec, its id, its overrides and its full config."""

    index: int
    id: str
    overrides: dict[str, Any]
    config: Scenario


@dataclass
class Sweep:
    """A resolved, validated sweep: every point's config is known before anything runs."""

    scenario: str
    keys: list[str]
    points: list[SweepPoint]
    source: str = ""
    fingerprint: str = ""

    def meta(self) -> dict[str, Any]:
        return {"scenario": self.scenario, "scenario_fingerprint": self.fingerprint,
                "keys": self.keys, "points": len(self.points)}


def scenario_fingerprint(config: Scenario) -> str:
    """A hash of a resolved scenario config (where it was read from left out)."""
    content = {k: v for k, v in config.to_dict().items() if k != "source"}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


def _strip_set_prefix(message: str) -> str:
    # a base: entry's KEY=VALUE messages start with '--set KEY: '; the sweep names the key itself
    if message.startswith("--set "):
        return message.split(": ", 1)[1] if ": " in message else message
    return message


def _validate_value(where: str, scenario: str, key: str, value: Any) -> None:
    try:
        load_scenario(scenario, {key: value})
    except ConfigError as err:
        raise ConfigError(f"{where}: {key} = {excerpt(value)} is invalid: {_strip_set_prefix(str(err))}") from None


def build_sweep(scenario: str, points: Sequence[dict[str, Any]], base: dict[str, Any] | None = None,
                where: str = "sweep") -> Sweep:
    """Resolve and validate ``points`` (dicts of dotted key → value) over ``base`` on ``scenario``.

    Every point's full config is loaded here, so nothing that could fail at load time is left
    for a worker to find out. Two points that resolve to the same overrides are an error.
    """
    base = dict(base or {})
    try:
        base_config = load_scenario(scenario, base)
    except ConfigError as err:
        raise ConfigError(f"{where}: {_strip_set_prefix(str(err))}") from None
    keys = list(base)
    for point in points:
        keys.extend(k for k in point if k not in keys)
    resolved: list[SweepPoint] = []
    seen: dict[str, int] = {}
    for i, point in enumerate(points):
        overrides = {**base, **point}
        try:
            config = load_scenario(scenario, overrides)
        except ConfigError as err:
            shown = ", ".join(f"{k}={excerpt(v)}" for k, v in point.items())
            raise ConfigError(f"{where}: point {i} ({shown}): {_strip_set_prefix(str(err))}") from None
        values = {key: _lookup(config, key) for key in overrides}
        pid = point_id(values)
        if pid in seen:
            shown = ", ".join(f"{k}={excerpt(v)}" for k, v in point.items())
            raise ConfigError(f"{where}: points {seen[pid]} and {i} are the same run ({shown})")
        seen[pid] = i
        resolved.append(SweepPoint(i, pid, values, config))
    return Sweep(str(scenario), keys, resolved, where, scenario_fingerprint(base_config))


def _scenario_of(spec_path: Path, value: Any) -> str:
    if not isinstance(value, str) or not value:
        raise ConfigError(f"{spec_path}: scenario: must be a shipped scenario name or a YAML path")
    if value in shipped_scenarios():
        return value
    beside = spec_path.parent / value
    return str(beside) if beside.is_file() else value


def _base_of(where: str, raw: Any) -> dict[str, Any]:
    if raw is None:
        return {}
    if isinstance(raw, list):  # --set style strings
        out: dict[str, Any] = {}
        for text in raw:
            if not isinstance(text, str) or "=" not in text:
                raise ConfigError(f"{where}: base: entries must be KEY=VALUE strings, got {excerpt(text)}")
            try:
                keys, value = parse_override(text)
            except ConfigError as err:
                raise ConfigError(f"{where}: base: {_strip_set_prefix(str(err))}") from None
            out[".".join(keys)] = value
        raw = out
    if not isinstance(raw, dict):
        raise ConfigError(f"{where}: base: must map dotted keys to values (or list KEY=VALUE strings)")
    return raw


def _grid_points(where: str, scenario: str, grid: Any) -> list[dict[str, Any]]:
    if not isinstance(grid, dict) or not grid:
        raise ConfigError(f"{where}: grid: must map at least one dotted key to a list of values")
    for key, values in grid.items():
        _check_key(f"{where}: grid", key)
        if not isinstance(values, list):
            raise ConfigError(f"{where}: grid.{key}: must be a list of values, got {excerpt(values)}")
        if not values:
            raise ConfigError(f"{where}: grid.{key}: the list is empty")
        for value in values:
            _validate_value(f"{where}: grid.{key}", scenario, key, value)
        if len({yaml_text(v) for v in values}) < len(values):
            raise ConfigError(f"{where}: grid.{key}: lists a value twice")
    keys = list(grid)
    if math.prod(len(grid[k]) for k in keys) > MAX_POINTS:
        raise ConfigError(f"{where}: grid: names more than {MAX_POINTS} points; split the sweep")
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def _random_points(where: str, scenario: str, spec: Any) -> list[dict[str, Any]]:
    if not isinstance(spec, dict):
        raise ConfigError(f"{where}: random: must be a mapping with n, seed and ranges")
    for key in spec:
        if key not in RANDOM_KEYS:
            raise ConfigError(f"{where}: unknown key 'random.{key}' (known: {', '.join(RANDOM_KEYS)})")
    n, seed, ranges = spec.get("n"), spec.get("seed", 0), spec.get("ranges")
    if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= MAX_POINTS:
        raise ConfigError(f"{where}: random.n: must be a whole number in [1, {MAX_POINTS}], got {excerpt(n)}")
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ConfigError(f"{where}: random.seed: must be a whole number >= 0, got {excerpt(seed)}")
    if not isinstance(ranges, dict) or not ranges:
        raise ConfigError(f"{where}: random.ranges: must map at least one dotted key to a range")
    draws: dict[str, Callable[[np.random.Generator], Any]] = {}
    for key in ranges:  # every key a name of the schema before they are sorted
        _check_key(f"{where}: random.ranges", key)
    for key in sorted(ranges):  # sorted: the draws do not depend on how the file orders its keys
        value = ranges[key]
        at = f"{where}: random.ranges.{key}"
        leaf = _check_key(f"{where}: random.ranges", key)
        if not isinstance(value, list):
            raise ConfigError(f"{at}: must be a list ([lo, hi] for a number, choices otherwise), got {excerpt(value)}")
        if not value:
            raise ConfigError(f"{at}: the range is empty")
        if leaf.kind in ((int, float), int):
            if len(value) != 2 or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value):
                raise ConfigError(f"{at}: must be [lo, hi] (two numbers), got {excerpt(value)}")
            lo, hi = value
            if lo > hi:
                raise ConfigError(f"{at}: the range [{lo}, {hi}] is empty (lo > hi)")
            for end in (lo, hi):
                _validate_value(at, scenario, key, end)
            if leaf.kind is int:
                if not (isinstance(lo, int) and isinstance(hi, int)):
                    raise ConfigError(f"{at}: {key} is a whole number: the range needs whole ends, "
                                      f"got {excerpt(value)}")
                # (mypy cannot type a lambda whose defaults bind the loop's values: the ignores below)
                draws[key] = lambda rng, lo=lo, hi=hi: int(rng.integers(lo, hi, endpoint=True))  # type: ignore[misc]
            else:
                draws[key] = lambda rng, lo=float(lo), hi=float(hi): float(rng.uniform(lo, hi))  # type: ignore[misc]
        elif leaf.kind in (str, bool):
            for choice in value:
                _validate_value(at, scenario, key, choice)
            draws[key] = lambda rng, choices=tuple(value): choices[int(rng.integers(len(choices)))]  # type: ignore[misc]
        else:
            raise ConfigError(f"{at}: {key} is a list-valued field: sweep it with grid:, not random:")
    rng = np.random.default_rng(seed)
    return [{key: draw(rng) for key, draw in draws.items()} for _ in range(n)]


def load_sweep(path: str | Path) -> Sweep:
    """Read, check and resolve a sweep spec file; nothing runs (see the module docstring)."""
    path = Path(path)
    data = read_yaml_file(path, "sweep spec file")
    where = str(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: must be a mapping with scenario and grid: or random:")
    for key in data:
        if key not in SPEC_KEYS:
            raise ConfigError(f"{where}: unknown key '{key}' (known: {', '.join(SPEC_KEYS)})")
    if "scenario" not in data:
        raise ConfigError(f"{where}: scenario: missing (a shipped scenario name or a YAML path)")
    scenario = _scenario_of(path, data["scenario"])
    try:
        load_scenario(scenario)
    except ConfigError as err:
        raise ConfigError(f"{where}: scenario: {err}") from None
    if ("grid" in data) == ("random" in data):
        raise ConfigError(f"{where}: give exactly one of grid: or random:")
    base = _base_of(where, data.get("base"))
    for key, value in base.items():
        _check_key(f"{where}: base", key)
        _validate_value(f"{where}: base", scenario, key, value)
    if "grid" in data:
        points = _grid_points(where, scenario, data["grid"])
        swept = list(data["grid"])
    else:
        points = _random_points(where, scenario, data["random"])
        swept = sorted(data["random"]["ranges"])
    clash = sorted(set(base) & set(swept))
    if clash:
        raise ConfigError(f"{where}: {clash[0]} is both in base: and swept")
    return build_sweep(scenario, points, base, where)
