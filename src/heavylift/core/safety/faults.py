"""Fault injection into the plant's sensors: the base F/T sensor and the joint encoders.

A scenario lists its faults under ``faults:`` (data, validated at load by :func:`check_faults`)::

    faults:
      - {sensor: ft, kind: bias, start: 12.0, value: 100.0, channel: fz}
      - {sensor: ft, kind: dropout, start: [10.0, 12.0], duration: 0.5}
      - {sensor: encoder, kind: nan, start: 20.0, joint: left_elbow}

Kinds (what the controller's side then receives):

* ``ft`` ``dropout``: no new sample. The driver re-delivers its last sample and its sample counter
  (:attr:`FtSensor.sequence <heavylift.sim.plant.FtSensor>`, exposed as the robot's
  ``wrench_sequence``) stops, as an F/T driver with a packet sequence number does.
* ``ft`` ``stuck``: new samples keep arriving (the counter runs) but every channel repeats the
  value it had when the fault began, as a hung sensor DSP does.
* ``ft`` ``nan``: the reading of ``channel`` (default ``all``) is NaN.
* ``ft`` ``bias``: ``value`` [N or N·m] is added to ``channel`` (default ``fz``) from ``start`` on.
* ``encoder`` ``nan``: ``joint`` reads NaN, position and velocity.
* ``encoder`` ``offset``: ``joint``'s position reading jumps by ``value`` [rad] (lost counts).

``start`` [s] is a time or a ``[lo, hi]`` window; ``joint`` may be ``random``. Both are drawn
from the run's seed on a stream of their own (:func:`resolve_faults`), so adding faults does not
change the sensor noise, and the same seed gives the same faults.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any, Sequence

import numpy as np
from numpy.typing import NDArray

from heavylift.exceptions import ConfigError, check_known_keys, excerpt

FT_KINDS: tuple[str, ...] = ("dropout", "stuck", "nan", "bias")
ENCODER_KINDS: tuple[str, ...] = ("nan", "offset")
KINDS: dict[str, tuple[str, ...]] = {"ft": FT_KINDS, "encoder": ENCODER_KINDS}
FT_CHANNELS: tuple[str, ...] = ("fx", "fy", "fz", "mx", "my", "mz")
FAULT_KEYS = {"sensor", "kind", "start", "duration", "value", "channel", "joint"}
#: The safety monitor's fault kind that detects each injected fault (see :mod:`heavylift.core.safety`).
DETECTED_AS: dict[tuple[str, str], str] = {
    ("ft", "dropout"): "ft_dropout",
    ("ft", "stuck"): "ft_stuck",
    ("ft", "nan"): "ft_nan",
    ("ft", "bias"): "ft_step",
    ("encoder", "nan"): "encoder_nan",
    ("encoder", "offset"): "encoder_jump",
}
#: Seed-stream tag for the fault draws, kept apart from the sensor-noise stream.
_FAULT_STREAM = 0xFA17


@dataclass(frozen=True)
class Fault:
    """One resolved fault.

    Attributes:
        sensor: ``ft`` or ``encoder``.
        kind: one of :data:`FT_KINDS` or :data:`ENCODER_KINDS`.
        start: onset [s].
        duration: how long it lasts [s] (``inf``: to the end of the run).
        value: bias [N or N·m] or encoder offset [rad] (0 where unused).
        channel: F/T channel 0…5, or -1 for all six; for encoders the joint index (paper order).
    """

    sensor: str
    kind: str
    start: float
    duration: float = math.inf
    value: float = 0.0
    channel: int = -1
    #: for encoders, the joint's name (of the run's robot; "": unnamed, the joint at ``channel``)
    joint: str = ""

    @property
    def label(self) -> str:
        """E.g. ``ft_bias`` or ``encoder_nan``."""
        return f"{self.sensor}_{self.kind}"

    @property
    def detected_as(self) -> str:
        """The safety monitor's fault kind expected for this fault."""
        return DETECTED_AS[(self.sensor, self.kind)]

    def active(self, t: float) -> bool:
        return self.start <= t < self.start + self.duration

    def describe(self) -> str:
        where = ""
        if self.sensor == "ft":
            where = " all channels" if self.channel < 0 else f" {FT_CHANNELS[self.channel]}"
        else:
            where = f" {self.joint or f'joint {self.channel}'}"
        extra = f" {self.value:+g}" if self.kind in ("bias", "offset") else ""
        return f"{self.label}{where}{extra} at {self.start:.3f} s"


@dataclass(frozen=True)
class FaultSpec:
    """One entry of a scenario's ``faults`` list, as written (validated by :func:`check_faults`).

    ``start`` [s] is a time or a ``(lo, hi)`` window; ``duration`` [s], ``value`` [N, N·m or rad],
    ``channel`` and ``joint`` are None where the entry leaves them out (their defaults apply in
    :func:`resolve_faults`). ``keys``: the keys the entry gave, in order (:meth:`to_dict` writes them back).
    """

    sensor: str
    kind: str
    start: float | tuple[float, float]
    duration: float | None = None
    value: float | None = None
    channel: str | None = None
    joint: str | int | None = None
    keys: tuple[str, ...] = field(default=(), compare=False, repr=False)

    @classmethod
    def from_dict(cls, item: dict[str, Any]) -> FaultSpec:
        """From a mapping checked by :func:`check_faults` (or any mapping of its keys, unchecked)."""
        start = item.get("start", 0.0)
        return cls(sensor=item.get("sensor", ""), kind=item.get("kind", ""),
                   start=tuple(start) if isinstance(start, list) else start,
                   duration=item.get("duration"), value=item.get("value"), channel=item.get("channel"),
                   joint=item.get("joint"), keys=tuple(item))

    def to_dict(self) -> dict[str, Any]:
        """The entry as YAML data: the keys it was written with, in their order, then any others set."""
        names = [f.name for f in fields(self) if f.name != "keys"]
        order = [k for k in self.keys if k in names] + [k for k in names if k not in self.keys]
        out: dict[str, Any] = {}
        for name in order:
            value = getattr(self, name)
            if value is not None:
                out[name] = list(value) if isinstance(value, tuple) else value
        return out


def _number(where: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ConfigError(f"{where}: {key}: must be a finite number, got {excerpt(value)}")
    return float(value)


def check_faults(where: str, faults: Any, joint_names: Sequence[str] | None = None, robot: str = "") -> None:
    """Validate a scenario's ``faults`` list; raises one :class:`ConfigError` line naming the key.

    ``joint_names``: the mapped joints of the run's robot (``robot``, its profile's name), which an
    encoder fault's ``joint`` must name or index; None checks only that it is a name, an index or
    ``random`` (the robot is not known yet, e.g. for one ``--set`` on its own).
    """
    if not isinstance(faults, list):
        raise ConfigError(f"{where}: faults: must be a list of fault mappings, got {excerpt(faults)}")
    for i, item in enumerate(faults):
        key = f"faults[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{where}: {key} must be a mapping (sensor, kind, start, ...), got {excerpt(item)}")
        check_known_keys(where, key, item, FAULT_KEYS)
        sensor = item.get("sensor")
        if not isinstance(sensor, str) or sensor not in KINDS:
            raise ConfigError(f"{where}: {key}.sensor must be one of {', '.join(KINDS)}, got {excerpt(sensor)}")
        kind = item.get("kind")
        if kind not in KINDS[sensor]:
            raise ConfigError(f"{where}: {key}.kind must be one of {', '.join(KINDS[sensor])} for sensor {sensor}, "
                              f"got {excerpt(kind)}")
        if "start" not in item:
            raise ConfigError(f"{where}: {key}.start is required (a time [s] or a [lo, hi] window)")
        start = item["start"]
        if isinstance(start, list):
            if len(start) != 2:
                raise ConfigError(f"{where}: {key}.start: a window must be [lo, hi], got {excerpt(start)}")
            lo, hi = (_number(where, f"{key}.start", v) for v in start)
            if not 0 <= lo <= hi:
                raise ConfigError(f"{where}: {key}.start: the window must satisfy 0 <= lo <= hi, got {excerpt(start)}")
        elif _number(where, f"{key}.start", start) < 0:
            raise ConfigError(f"{where}: {key}.start: must be >= 0, got {excerpt(start)}")
        if "duration" in item and _number(where, f"{key}.duration", item["duration"]) <= 0:
            raise ConfigError(f"{where}: {key}.duration: must be > 0, got {excerpt(item['duration'])}")
        needs_value = kind in ("bias", "offset")
        if needs_value and "value" not in item:
            raise ConfigError(f"{where}: {key}.value is required for kind {kind} ([N], [N·m] or [rad])")
        if "value" in item:
            if not needs_value:
                raise ConfigError(f"{where}: {key}.value: kind {kind} takes no value")
            if _number(where, f"{key}.value", item["value"]) == 0:
                raise ConfigError(f"{where}: {key}.value: must not be 0")
        if "channel" in item:
            if sensor != "ft":
                raise ConfigError(f"{where}: {key}.channel is for sensor ft; encoders take joint")
            if kind not in ("nan", "bias"):
                raise ConfigError(f"{where}: {key}.channel: kind {kind} acts on the whole sensor, it takes no channel")
            allowed = FT_CHANNELS + (("all",) if kind == "nan" else ())
            if item["channel"] not in allowed:
                raise ConfigError(f"{where}: {key}.channel must be one of {', '.join(allowed)}, "
                                  f"got {excerpt(item['channel'])}")
        if "joint" in item:
            if sensor != "encoder":
                raise ConfigError(f"{where}: {key}.joint is for sensor encoder; the F/T sensor takes channel")
            joint = item["joint"]
            if isinstance(joint, bool) or not isinstance(joint, (int, str)):
                raise ConfigError(f"{where}: {key}.joint must be a joint name, an index or random, "
                                  f"got {excerpt(joint)}")
            if joint_names is not None:
                check_fault_joint(where, key, joint, joint_names, robot)
        elif sensor == "encoder":
            raise ConfigError(f"{where}: {key}.joint is required for sensor encoder (a name, an index or random)")


def check_fault_joint(where: str, key: str, joint: str | int, joint_names: Sequence[str], robot: str) -> None:
    """An encoder fault's ``joint``: one of the robot's mapped joint names, an index or ``random``."""
    n = len(joint_names)
    valid_index = isinstance(joint, int) and not isinstance(joint, bool) and 0 <= joint < n
    if not (valid_index or joint == "random" or joint in joint_names):
        of = f" of the robot '{robot}'" if robot else ""
        raise ConfigError(f"{where}: {key}.joint must be a joint{of} (one of its {n} mapped joints' names, "
                          f"an index 0-{n - 1} or random), got {excerpt(joint)}")


def resolve_faults(faults: Sequence[FaultSpec], seed: int, joint_names: tuple[str, ...]) -> list[Fault]:
    """Turn a validated ``faults`` list into :class:`Fault` values, drawing windows and random joints
    (of ``joint_names``, the run's robot's joints in the paper's order)."""
    rng = np.random.default_rng((seed, _FAULT_STREAM))
    out = []
    for item in faults:
        start = item.start
        # always draw, so one fault's window does not shift the draws of the next
        u = rng.random()
        j = int(rng.integers(len(joint_names)))
        t0 = float(start[0] + u * (start[1] - start[0])) if isinstance(start, tuple) else float(start)
        sensor, kind = item.sensor, item.kind
        if sensor == "ft":
            default = "fz" if kind == "bias" else "all"
            name = item.channel if item.channel is not None else default
            channel = -1 if name == "all" else FT_CHANNELS.index(name)
        else:
            joint = item.joint
            if joint == "random":
                channel = j
            elif isinstance(joint, int):
                channel = joint
            elif joint in joint_names:
                channel = joint_names.index(joint)
            else:
                raise ConfigError(f"faults: joint '{joint}' is not a joint of the robot "
                                  f"({', '.join(joint_names)})")
            if not 0 <= channel < len(joint_names):
                raise ConfigError(f"faults: joint index {channel} is out of the robot's 0-{len(joint_names) - 1}")
        duration = item.duration if item.duration is not None else math.inf
        out.append(Fault(sensor, kind, t0, float(duration), float(item.value if item.value is not None else 0.0),
                         channel, joint_names[channel] if sensor == "encoder" else ""))
    return out


class FaultInjector:
    """Applies the faults to the readings the plant's sensors deliver.

    Args:
        faults: the resolved faults of a run.
    """

    def __init__(self, faults: list[Fault]) -> None:
        self.faults = list(faults)
        self._ft = [f for f in self.faults if f.sensor == "ft"]
        self._encoder = [f for f in self.faults if f.sensor == "encoder"]
        self._delivered = np.zeros(6)
        self._frozen: dict[int, NDArray[np.float64]] = {}

    def deliver_wrench(self, t: float, value: NDArray[np.float64]) -> bool:
        """:meth:`wrench` in place: ``value`` [N, N·m] (6,) becomes the sample delivered at ``t``
        [s]; True when it is new (a dropout delivers the previous one again)."""
        delivered, fresh = self.wrench(t, value)
        value[:] = delivered
        return fresh

    def wrench(self, t: float, reading: NDArray[np.float64]) -> tuple[NDArray[np.float64], bool]:
        """The F/T sample delivered at time ``t`` [s] for the true ``reading``, and whether it is new."""
        if not self._ft:
            return reading, True
        value = np.array(reading, dtype=float)
        fresh = True
        for i, fault in enumerate(self._ft):
            if not fault.active(t):
                continue
            channels = slice(None) if fault.channel < 0 else slice(fault.channel, fault.channel + 1)
            if fault.kind == "dropout":
                fresh = False
            elif fault.kind == "stuck":
                frozen = self._frozen.setdefault(i, self._delivered.copy())
                value[channels] = frozen[channels]
            elif fault.kind == "nan":
                value[channels] = np.nan
            elif fault.kind == "bias":
                value[channels] += fault.value
        if not fresh:
            return self._delivered.copy(), False
        self._delivered[:] = value
        return value, True

    def encoders(self, t: float, q: NDArray[np.float64],
                 qdot: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The encoder readings (position [rad], velocity [rad/s]) delivered at time ``t`` [s]."""
        active = [f for f in self._encoder if f.active(t)]
        if not active:
            return q, qdot
        q, qdot = np.array(q, dtype=float), np.array(qdot, dtype=float)
        for fault in active:
            if fault.kind == "nan":
                q[fault.channel] = np.nan
                qdot[fault.channel] = np.nan
            elif fault.kind == "offset":
                q[fault.channel] += fault.value
        return q, qdot
