"""The sections of ``controller.KIND``: each registered controller's own settings
(:data:`heavylift.core.control.registry.CONTROLLERS`, its ``settings_class``), with every key's range.

``controller.qp.*`` are the QP's (:class:`~heavylift.core.control.qp.controller.QpSettings`; the
defaults are that class's, not written again). The keys were flat before (``controller.qp_effort_weight``):
:func:`nest_flat_keys` still reads those, with one deprecation line naming the file and the new key.
"""

from __future__ import annotations

import dataclasses
import sys
from dataclasses import dataclass
from typing import Any

from heavylift.core.control.qp.controller import QpSettings
from heavylift.core.control.registry import CONTROLLERS
from heavylift.exceptions import ConfigError
from heavylift.scenario.fields import Field, between, leaf, number, up_to, vector

QP_SOLVERS = ("daqp", "proxqp", "quadprog")  # dense qpsolvers back-ends (heavylift.core.control.qp.controller)

_QP = QpSettings()


@dataclass(frozen=True)
class QpSection:
    """``controller.qp``: the QP's weights, gains and constraints (:class:`QpSettings`; its ZMP margin
    is the balance watch's pause margin, ``safety.balance.zmp_pause_margin_m``, not a key here)."""

    solver: str = leaf(Field(_QP.solver, str, lambda v: v in QP_SOLVERS, f"one of {', '.join(QP_SOLVERS)}"))
    palm_kp: float = leaf(between(_QP.palm_kp, 0.0, 1e5, " 1/s²"))
    palm_kd: float = leaf(between(_QP.palm_kd, 0.0, 1e4, " 1/s"))
    palm_rot_kp: float = leaf(between(_QP.palm_rot_kp, 0.0, 1e5, " 1/s²"))
    palm_rot_kd: float = leaf(between(_QP.palm_rot_kd, 0.0, 1e4, " 1/s"))
    com_kp: float = leaf(between(_QP.com_kp, 0.0, 1e5, " 1/s²"))
    com_kd: float = leaf(between(_QP.com_kd, 0.0, 1e4, " 1/s"))
    posture_kp: float = leaf(between(_QP.posture_kp, 0.0, 1e5, " 1/s²"))
    posture_kd: float = leaf(between(_QP.posture_kd, 0.0, 1e4, " 1/s"))
    palm_weight: float = leaf(between(_QP.palm_weight, 0.0, 1e6))
    com_weight: tuple[float, ...] = leaf(vector(list(_QP.com_weight), 3, lambda v: min(v) >= 0 and max(v) <= 1e6,
                                                "all in [0, 1e+06]"))  # x, y, z
    posture_weight: float = leaf(up_to(_QP.posture_weight, 1e6))
    # the trunk joints' posture weight is posture_weight times this (heavylift.core.control.qp.controller)
    trunk_posture_factor: float = leaf(up_to(_QP.trunk_posture_factor, 1e6))
    torque_weight: float = leaf(between(_QP.torque_weight, 0.0, 1e6, " 1/(N·m)²"))
    # the effort Σ (τ_j/τ_max,j)²'s weight in the QP's cost (docs/qp.md, "Torque effort and CoM weight")
    effort_weight: float = leaf(between(_QP.effort_weight, 0.0, 1e6))
    polygon_sides: int = leaf(Field(_QP.polygon_sides, int, lambda v: 3 <= v <= 256, "in [3, 256]"))
    horizon_s: float = leaf(up_to(_QP.horizon_s, 10.0, " s"))
    # 0: the joint range over horizon_s; > 0: braking in time at this deceleration (docs/qp.md)
    joint_deceleration: float = leaf(between(_QP.joint_deceleration, 0.0, 1e4, " rad/s²"))
    joint_velocity: float = leaf(up_to(_QP.joint_velocity, 100.0, " rad/s"))
    squeeze_deadband: float = leaf(between(_QP.squeeze_deadband, 0.0, 1.0, " m"))
    rotation_deadband: float = leaf(between(_QP.rotation_deadband, 0.0, 3.15, " rad"))
    load_cutoff_hz: float = leaf(up_to(_QP.load_cutoff_hz, 500.0, " Hz"))
    zmp_observer_hz: float = leaf(between(_QP.zmp_observer_hz, 0.0, 500.0, " Hz"))  # 0: off
    zmp_observer_limit: float = leaf(between(_QP.zmp_observer_limit, 0.0, 1.0, " m"))
    torque_headroom: float = leaf(number(_QP.torque_headroom, lambda v: 0 < v <= 1, "in (0, 1]"))
    load_feedforward: str = leaf(Field(_QP.load_feedforward, str, lambda v: v in ("estimate", "epsilon"),
                                       "estimate or epsilon"))

    @property
    def settings(self) -> QpSettings:
        """The QP controller's settings (its ZMP margin the class default until the factory sets the watch's)."""
        return QpSettings(**{f.name: getattr(self, f.name) for f in dataclasses.fields(QpSettings)
                             if f.name != "zmp_margin"})


#: The section of each registered controller that has settings, by its kind.
CONTROLLER_SECTIONS: dict[str, type[Any]] = {"qp": QpSection}

for _kind, _cls in CONTROLLERS.items():  # a controller with settings needs its section (and bounds) here
    if (getattr(_cls, "settings_class", None) is None) != (_kind not in CONTROLLER_SECTIONS):
        raise ImportError(f"controller {_kind!r}: its settings_class and CONTROLLER_SECTIONS disagree "
                          "(a controller with settings needs a section here, one without none)")


def nest_flat_keys(where: str, section: dict[str, Any], prefix: str, said: set[tuple[str, str]]) -> dict[str, Any]:
    """``section`` (a ``controller`` mapping) with its old flat keys (``qp_effort_weight``) moved
    into their kind's section (``qp: {effort_weight: ...}``), and one deprecation line per source
    (``where``) naming the new keys; ``said`` holds the lines already written in this process."""
    moved: list[tuple[str, str]] = []
    out = dict(section)
    for key in section:
        kind, _, name = key.partition("_")
        fields = CONTROLLER_SECTIONS.get(kind)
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
