"""Sweeps: many closed-loop runs over scenario keys, on local worker processes or a Ray cluster.

A sweep spec is YAML data::

    scenario: pickup               # a shipped scenario name, or a path (relative to the spec)
    base: {planner.tau: 0.3}       # optional: fixed overrides, as with ``--set``
    grid:                          # either the product of lists ...
      object.mass: [10, 20, 30]
      planner.kind: [bpb, bp]
    random:                        # ... or n uniform draws (numbers: [lo, hi]; others: choices)
      n: 50
      seed: 1
      ranges: {object.mass: [5, 30], planner.kind: [bpb, bp]}

:func:`load_sweep` checks all of it, and resolves every point through
:func:`heavylift.config.load_scenario`, before any run starts: a bad key or value is one line
naming the spec file and the key. A point is identified by a hash of its resolved overrides
(:func:`point_id`), so a sweep killed at any moment and restarted with ``resume=True`` runs
each missing point once and never repeats a finished one.

Results go to one CSV table, one row per point (its swept keys, then its summary), appended and
flushed as each point finishes, then sorted into spec order when the sweep completes, and then
written again with typed columns as ``results.parquet`` (:mod:`heavylift.results_table`): both
are pure functions of the spec (the same on every backend). Wall times, which are not, go to a
separate ``timings.csv``.
"""

from __future__ import annotations

import csv
import difflib
import hashlib
import io
import itertools
import json
import math
import os
import signal
import re
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np
import yaml

from heavylift.config import SCHEMA, Field, load_scenario, parse_override, read_yaml_file, shipped_scenarios
from heavylift.exceptions import ConfigError, HeavyliftError, excerpt
from heavylift.outputs import check_output_dir, mark_folder, write_atomically
from heavylift.results_table import parquet_path, read_rows, spec_metadata, write_parquet

RESULTS_FILE = "results.csv"
TIMINGS_FILE = "timings.csv"
META_FILE = "sweep.json"

SPEC_KEYS = ("scenario", "base", "grid", "random")
RANDOM_KEYS = ("n", "seed", "ranges")

#: Summary entries that depend on the machine, not on the config: kept out of the results table.
TIMING_KEYS = ("wall_time_s", "real_time_factor")

#: Keys a sweep may not set: filled in by the loader itself.
UNSWEEPABLE = ("source",)

#: Most points a sweep spec may name (grid product or random.n), and most worker processes.
MAX_POINTS = 100_000
MAX_WORKERS = 256


class SweepError(HeavyliftError):
    """A sweep cannot start or go on (its output folder, its backend, a failed point)."""


# --------------------------------------------------------------------------- keys and values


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
        hint = f" (did you mean '{close[0]}'?)" if close else " (see heavylift.config.SCHEMA)"
        raise ConfigError(f"{where}: unknown key '{key}'{hint}")
    return _LEAVES[key]


def yaml_text(value: Any) -> str:
    """``value`` as YAML flow text that ``yaml.safe_load`` reads back as the same value."""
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


def override_strings(overrides: dict[str, Any]) -> list[str]:
    """``{key: value}`` as the ``KEY=VALUE`` strings of ``load_scenario``'s ``--set``."""
    return [f"{key}={yaml_text(value)}" for key, value in overrides.items()]


def _lookup(config: dict[str, Any], key: str) -> Any:
    value: Any = config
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


# --------------------------------------------------------------------------- the spec


@dataclass
class SweepPoint:
    """One run of a sweep: its place in the spec, its id, its overrides and its full config."""

    index: int
    id: str
    overrides: dict[str, Any]
    config: dict[str, Any]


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


def scenario_fingerprint(config: dict[str, Any]) -> str:
    """A hash of a resolved scenario config (where it was read from left out)."""
    content = {k: v for k, v in config.items() if k != "source"}
    return hashlib.sha256(json.dumps(content, sort_keys=True).encode()).hexdigest()[:16]


def _strip_set_prefix(message: str) -> str:
    # load_scenario's override messages start with '--set KEY: '; the sweep names the key itself
    if message.startswith("--set "):
        return message.split(": ", 1)[1] if ": " in message else message
    return message


def _validate_value(where: str, scenario: str, key: str, value: Any) -> None:
    try:
        load_scenario(scenario, override_strings({key: value}))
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
        base_config = load_scenario(scenario, override_strings(base))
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
            config = load_scenario(scenario, override_strings(overrides))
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


# --------------------------------------------------------------------------- one point


def consumed_torque(tau: np.ndarray) -> float:
    """Mean over the run of Στ², the consumed torque of the paper's Fig. 5 [N²·m²]."""
    tau = np.asarray(tau, dtype=float)
    return float(np.mean(np.sum(tau * tau, axis=1))) if len(tau) else math.nan


def run_config(config: dict[str, Any]) -> tuple[dict[str, Any], dict[str, Any]]:
    """One closed-loop run of a resolved config: (its summary, its timings).

    The summary is :func:`heavylift.metrics.summarize` plus ``torque_sq_mean`` [N²·m²], less
    the wall-clock entries, which are returned apart because they differ from machine to machine.
    """
    from heavylift.metrics import summarize
    from heavylift.simulation import run_scenario

    result = run_scenario(config)
    summary = summarize(result)
    summary["torque_sq_mean"] = consumed_torque(result.log.arrays()["tau"])
    timings = {key: summary.pop(key) for key in TIMING_KEYS if key in summary}
    return summary, timings


def run_point(overrides: dict[str, Any], scenario: str = "pickup") -> dict[str, Any]:
    """The summary of one run of ``scenario`` with ``overrides`` (dotted key → value)."""
    return run_config(load_scenario(scenario, override_strings(overrides)))[0]


# --------------------------------------------------------------------------- the table


def _complete_lines(path: Path) -> None:
    """Cut a half-written last line (a process killed mid-write) off ``path``."""
    with open(path, "rb+") as f:
        data = f.read()
        end = data.rfind(b"\n") + 1
        if end < len(data):
            f.truncate(end)


class AppendTable:
    """A CSV file that gains one flushed row at a time and survives being killed at any moment.

    The header is the union of the columns seen so far; a row bringing a new column rewrites
    the file (atomically) with the wider header, which happens at most a few times.
    """

    def __init__(self, path: Path, first_columns: Sequence[str], resume: bool) -> None:
        self.path = Path(path)
        self.columns: list[str] = list(first_columns)
        self.rows: list[dict[str, str]] = []
        self.dropped: list[str] = []  # why each unreadable row was dropped (it runs again)
        twin = parquet_path(self.path)
        if resume and not self.path.exists() and twin.exists():  # only the Parquet table is left
            rows = read_rows(twin)
            self.columns += [name for name in (rows[0] if rows else {}) if name not in self.columns]
            self.rows = rows
            self._rewrite()
        elif resume and self.path.exists():
            _complete_lines(self.path)
            reader = csv.DictReader(io.StringIO(self._readable_text(), newline=""))
            for name in reader.fieldnames or []:
                if name not in self.columns:
                    self.columns.append(name)
            width = len(reader.fieldnames or [])
            for row in reader:
                if None in row or None in row.values() or len(row) != width:  # torn: run it again
                    self.dropped.append(f"{row.get('point_id') or 'a row'}: torn")
                    continue
                self.rows.append(row)
            self._rewrite()
        else:
            self._rewrite()
        self._file = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115 - kept open for appends, closed by close()

    def _readable_text(self) -> str:
        """The file's text, less the lines that are not UTF-8 (counted in :attr:`dropped`)."""
        try:
            raw = self.path.read_bytes()
        except OSError as err:
            raise SweepError(f"{self.path}: cannot read: {err.strerror or err}") from None
        lines = raw.splitlines(keepends=True)
        kept = []
        for number, line in enumerate(lines):
            try:
                kept.append(line.decode("utf-8"))
            except UnicodeDecodeError:
                if number == 0:
                    raise SweepError(f"{self.path}: the header is not UTF-8 text: not a heavylift table; "
                                     "use another --out") from None
                self.dropped.append(f"line {number + 1}: not UTF-8")
        return "".join(kept)

    def _rewrite(self, rows: Sequence[dict[str, str]] | None = None) -> None:
        rows = self.rows if rows is None else rows
        buffer = io.StringIO()
        writer = csv.DictWriter(buffer, self.columns, restval="", lineterminator="\n")
        writer.writeheader()
        writer.writerows(rows)
        _write_atomically(self.path, buffer.getvalue())

    def append(self, row: dict[str, Any]) -> None:
        text_row = {key: table_text(value) for key, value in row.items()}
        new = [key for key in text_row if key not in self.columns]
        self.rows.append(text_row)
        if new:
            self._file.close()
            self.columns.extend(new)
            self._rewrite()
            self._file = open(self.path, "a", newline="", encoding="utf-8")  # noqa: SIM115 - kept open for appends, closed by close()
            return
        buffer = io.StringIO()
        csv.DictWriter(buffer, self.columns, restval="", lineterminator="\n").writerow(text_row)
        self._file.write(buffer.getvalue())  # one write per row: a kill tears at most this line
        self._file.flush()
        os.fsync(self._file.fileno())

    def finish(self, order: Sequence[str], key: str = "point_id") -> None:
        """Rewrite the rows sorted by ``order`` (the values of column ``key``) and close."""
        self._file.close()
        rank = {value: i for i, value in enumerate(order)}
        latest = {row.get(key, ""): row for row in self.rows}  # a point run twice (torn row): the last
        self.rows = sorted(latest.values(), key=lambda row: rank.get(row.get(key, ""), len(rank)))
        self._rewrite()

    def close(self) -> None:
        self._file.close()


def _write_atomically(path: Path, text: str) -> None:
    write_atomically(path, text)


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a results table, ``.csv`` or ``.parquet``, as strings (as the CSV holds them)."""
    return read_rows(path)


# --------------------------------------------------------------------------- backends


class Backend(Protocol):
    """Runs ``work(item)`` for every item and yields (index, result) as each finishes."""

    name: str

    def map_unordered(self, work: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]: ...

    def close(self) -> None: ...


@dataclass(frozen=True)
class WorkFailed:
    """What a worker sends back instead of a result when the work raised."""

    message: str


def _indexed(job: tuple[Callable[[Any], Any], int, Any]) -> tuple[int, Any]:
    work, index, item = job
    try:
        return index, work(item)
    except Exception as err:  # sent back as data: any exception, picklable or not, reaches the driver
        return index, WorkFailed(f"{type(err).__name__}: {err}")


def _worker_init() -> None:
    # Ctrl-C goes to the whole process group: only the parent should answer it, once
    signal.signal(signal.SIGINT, signal.SIG_IGN)


#: One thread per worker for the linear algebra libraries: N workers on N cores, not N².
_SINGLE_THREAD_ENV = {name: "1" for name in
                      ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS", "NUMEXPR_NUM_THREADS")}


@contextmanager
def _environment(values: dict[str, str]) -> Iterator[None]:
    saved = {name: os.environ.get(name) for name in values}
    for name, value in values.items():
        os.environ.setdefault(name, value)
    try:
        yield
    finally:
        for name, old in saved.items():
            if old is None:
                os.environ.pop(name, None)
            else:
                os.environ[name] = old


@dataclass
class ProcessBackend:
    """Local worker processes (``spawn``ed, one run at a time each)."""

    workers: int = field(default_factory=lambda: os.cpu_count() or 1)
    name: str = "processes"

    def __post_init__(self) -> None:
        if not 1 <= self.workers <= MAX_WORKERS:
            raise SweepError(f"--workers must be in [1, {MAX_WORKERS}], got {self.workers}")

    def map_unordered(self, work: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        import multiprocessing

        if not items:
            return
        with _environment(_SINGLE_THREAD_ENV):
            pool = multiprocessing.get_context("spawn").Pool(min(self.workers, len(items)), _worker_init)
        try:
            jobs = [(work, i, item) for i, item in enumerate(items)]
            yield from pool.imap_unordered(_indexed, jobs, chunksize=1)
            pool.close()
        except BaseException:
            pool.terminate()  # a kill or an error: stop the runs in flight now, not when they end
            raise
        finally:
            pool.join()

    def close(self) -> None:
        pass


RAY_MISSING = ("--ray needs Ray, an optional extra: pip install 'heavylift[ray]' "
               "(in this repository: uv sync --extra ray)")


def import_ray() -> Any:
    """``ray``, or a one-line error naming the extra that brings it.

    Ray's own ``uv run`` integration is turned off (unless the user set it): under ``uv run`` it
    would start every worker through ``uv run`` in a copy of the project, which builds a fresh
    environment without the optional extras (and so without Ray) instead of using this one.
    """
    os.environ.setdefault("RAY_ENABLE_UV_RUN_RUNTIME_ENV", "0")
    try:
        import ray
    except ImportError:
        raise SweepError(RAY_MISSING) from None
    return ray


@dataclass
class RayBackend:
    """Ray tasks (one CPU each) on a Ray cluster.

    ``address`` is what ``ray.init`` takes: ``"auto"`` for the cluster this machine belongs
    to (``ray start --head`` started one), ``"ray://HOST:10001"`` for a remote one, ``"local"``
    to start a private one here. If Ray is already initialised in this process (a notebook, a
    test), that cluster is used and left running.
    """

    address: str | None = "auto"
    name: str = "ray"
    _ray: Any = None
    _owned: bool = False

    def __post_init__(self) -> None:
        ray = import_ray()
        self._ray = ray
        if ray.is_initialized():
            return
        address = None if self.address in (None, "local") else self.address
        # a private cluster binds to loopback: nothing of it is reachable from, or sent to, the network
        local = {"_node_ip_address": "127.0.0.1"} if address is None else {}
        try:
            ray.init(address=address, include_dashboard=False, log_to_driver=False,
                     logging_level="ERROR", runtime_env={"env_vars": _SINGLE_THREAD_ENV}, **local)
        except (ConnectionError, RuntimeError, ValueError) as err:
            first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
            raise SweepError(f"--ray {self.address}: cannot connect to a Ray cluster ({first}); "
                             "start one with 'ray start --head', or use --ray local") from None
        self._owned = True

    def map_unordered(self, work: Callable[[Any], Any], items: Sequence[Any]) -> Iterator[tuple[int, Any]]:
        ray = self._ray
        task = ray.remote(num_cpus=1, max_retries=0)(_indexed)
        pending = [task.remote((work, i, item)) for i, item in enumerate(items)]
        try:
            while pending:
                done, pending = ray.wait(pending, num_returns=1)
                for ref in done:
                    try:
                        yield ray.get(ref)
                    except ray.exceptions.RayTaskError as err:
                        raise err.as_instanceof_cause() from None
        except BaseException:
            for ref in pending:
                ray.cancel(ref, force=True)
            raise

    def close(self) -> None:
        if self._owned and self._ray.is_initialized():
            self._ray.shutdown()
            self._owned = False


def make_backend(workers: int | None = None, ray: str | None = None) -> Backend:
    """The backend the CLI arguments ask for: Ray tasks if ``ray`` is given, else processes."""
    if ray is not None:
        return RayBackend(ray)
    return ProcessBackend(workers) if workers is not None else ProcessBackend()


# --------------------------------------------------------------------------- the engine


@dataclass
class Job:
    """A unit of work of the engine: a row of the results table once it has run."""

    id: str
    columns: dict[str, Any]  # what the row holds before the work's own results
    payload: Any


def prepare_out_dir(out_dir: Path, meta: dict[str, Any], resume: bool, results_file: str = RESULTS_FILE,
                    kind: str = "sweep") -> None:
    """Create ``out_dir`` for a new run, or check that it holds the same work to resume.

    A folder that exists is used only if it is empty or a heavylift folder of ``kind``
    (:func:`heavylift.outputs.check_output_dir`): a sweep never writes into a user's folder.
    """
    out_dir = check_output_dir(out_dir, kind)
    meta_path = out_dir / META_FILE
    if meta_path.exists() or (out_dir / results_file).exists():
        if not resume:
            raise SweepError(f"{out_dir}: holds a sweep already: pass --resume to finish it, or choose another --out")
        try:
            old = json.loads(meta_path.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            raise SweepError(f"{meta_path}: missing or unreadable: cannot tell which sweep {out_dir} holds") from None
        for key, value in json.loads(json.dumps(meta)).items():  # as the file holds it: lists, not tuples
            if key != "points" and old.get(key) != value:
                raise SweepError(f"{out_dir}: holds a different sweep ({key} differs); use another --out")
        return
    out_dir.mkdir(parents=True, exist_ok=True)
    mark_folder(out_dir, kind)
    _write_atomically(meta_path, json.dumps(meta, indent=2) + "\n")


def run_jobs(jobs: Sequence[Job], work: Callable[[Any], tuple[dict[str, Any], dict[str, Any]]],
             out_dir: Path, backend: Backend, resume: bool = False, progress: bool = True,
             desc: str = "sweep", results_file: str = RESULTS_FILE, strict: bool = True,
             spec: str | None = None) -> list[dict[str, str]]:
    """Run every job not yet in ``out_dir``'s table; return the table's rows in job order.

    ``work(payload)`` returns (results, timings); the row is ``point_id``, the job's columns,
    then the results. Rows are appended as jobs finish; when all are done, the table is
    rewritten in job order and written again, typed, as its Parquet twin (``spec``, the text of
    what was asked for, goes into its metadata; :mod:`heavylift.results_table`). With ``strict``,
    rows of jobs not in ``jobs`` are an error (the folder holds another sweep); without, they are
    kept (a search that adds jobs in rounds).
    """
    out_dir = Path(out_dir)
    ids = [job.id for job in jobs]
    if len(set(ids)) != len(ids):
        raise SweepError("two jobs share an id")
    first = ["point_id", *(jobs[0].columns if jobs else [])]
    table = AppendTable(out_dir / results_file, first, resume)
    timings = AppendTable(out_dir / TIMINGS_FILE, ["point_id", *TIMING_KEYS], resume)
    known = set(ids)
    try:
        if resume:
            _drop_corrupted_rows(table, {job.id: job for job in jobs}, desc)
        foreign = [row.get("point_id", "") for row in table.rows if row.get("point_id") not in known]
        if foreign and strict:
            raise SweepError(f"{out_dir / results_file}: holds points that are not in this sweep "
                             f"(e.g. {foreign[0]}): use another --out")
        finished = {row["point_id"] for row in table.rows}
        todo = [job for job in jobs if job.id not in finished]
        from tqdm import tqdm

        bar = tqdm(total=len(jobs), initial=len(jobs) - len(todo), desc=desc, unit="run", file=sys.stderr,
                   disable=not progress, mininterval=0.5, smoothing=0.1, dynamic_ncols=True)
        try:
            for index, outcome in backend.map_unordered(work, [job.payload for job in todo]):
                job = todo[index]
                if isinstance(outcome, WorkFailed):
                    shown = ", ".join(f"{k}={v}" for k, v in job.columns.items())
                    raise SweepError(f"{desc}: the run of {shown or job.id} failed: {outcome.message} "
                                     f"(the finished points are kept in {out_dir}: fix it, then --resume)")
                results, times = outcome
                # timings first: a kill between the two leaves the point unfinished, so it runs again
                timings.append({"point_id": job.id, **times, "finished_unix_s": time.time()})
                table.append({"point_id": job.id, **job.columns, **results})
                bar.update(1)
        finally:
            bar.close()
    except BaseException:
        table.close()
        timings.close()
        raise
    table.finish(ids)
    timings.finish(ids)
    write_parquet(table.path, table.columns, table.rows, spec_metadata(out_dir / META_FILE, spec))
    return [row for row in table.rows if row["point_id"] in known]


def _spec_text(sweep: Sweep) -> str:
    """The sweep's spec file as written, or (a sweep built in code) its points' overrides in YAML."""
    try:
        return Path(sweep.source).read_text(encoding="utf-8")
    except (OSError, ValueError):
        return yaml.safe_dump({"scenario": sweep.scenario, "points": [p.overrides for p in sweep.points]},
                              sort_keys=False)


_POINT_ID = re.compile(r"[0-9a-f]{16}")


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def row_problem(row: dict[str, str], job: Job | None, kinds: dict[str, str]) -> str | None:
    """Why a row read back from a table cannot be kept, or None.

    A row is kept when its id is an id, its point's own columns are what that id names, and
    every result cell parses as the kind its column holds (``kinds``: number or bool).
    """
    pid = row.get("point_id") or ""
    if not _POINT_ID.fullmatch(pid):
        return f"point_id {excerpt(pid)} is not a point id"
    if job is None:
        return None  # another sweep's point: the caller decides
    for column, value in job.columns.items():
        if row.get(column) != table_text(value):
            return f"point {pid}: {column} is {excerpt(row.get(column))}, its id names {table_text(value)}"
    for column, kind in kinds.items():
        text = row.get(column) or ""
        if column in job.columns or not text:
            continue
        if (kind == "number" and not _is_number(text)) or (kind == "bool" and text not in ("True", "False")):
            return f"point {pid}: {column} {excerpt(text)} is not a {kind}"
    return None


def _column_kinds(rows: Sequence[dict[str, str]], columns: Sequence[str]) -> dict[str, str]:
    """The kind of each column that most of its filled cells share: number, bool (or nothing)."""
    kinds = {}
    for column in columns:
        cells = [row.get(column) or "" for row in rows]
        cells = [c for c in cells if c]
        if not cells:
            continue
        if sum(c in ("True", "False") for c in cells) * 2 > len(cells):
            kinds[column] = "bool"
        elif sum(_is_number(c) for c in cells) * 2 > len(cells):
            kinds[column] = "number"
    return kinds


def _drop_corrupted_rows(table: AppendTable, jobs: dict[str, Job], desc: str) -> None:
    """Drop the rows of a resumed table that cannot be trusted (they run again) and say how many."""
    kinds = _column_kinds(table.rows, [c for c in table.columns if c != "point_id"])
    kept, why = [], list(table.dropped)
    for row in table.rows:
        problem = row_problem(row, jobs.get(row.get("point_id") or ""), kinds)
        if problem is None:
            kept.append(row)
        else:
            why.append(problem)
    if len(kept) < len(table.rows):
        table.rows = kept
        table._file.close()
        table._rewrite()
        table._file = open(table.path, "a", newline="", encoding="utf-8")  # noqa: SIM115 - kept open for appends, closed by close()
    if why:
        print(f"heavylift: {desc} --resume: {len(why)} corrupted row{'s' if len(why) > 1 else ''} of "
              f"{table.path.name} will run again ({why[0]}{'; ...' if len(why) > 1 else ''})", file=sys.stderr)


def run_sweep(sweep: Sweep, out_dir: str | Path, backend: Backend | None = None, resume: bool = False,
              progress: bool = True) -> list[dict[str, str]]:
    """Run ``sweep`` into ``out_dir/results.csv`` (see the module docstring); returns its rows."""
    out_dir = Path(out_dir)
    prepare_out_dir(out_dir, sweep.meta(), resume)
    jobs = [Job(p.id, {"index": p.index, **p.overrides}, p.config) for p in sweep.points]
    owned = backend is None
    backend = backend or ProcessBackend()
    try:
        return run_jobs(jobs, run_config, out_dir, backend, resume, progress, spec=_spec_text(sweep))
    finally:
        if owned:
            backend.close()
