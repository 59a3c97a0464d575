"""Scenario files: YAML data validated at load against a schema, with ``--set`` overrides.

The schema is :data:`SCHEMA`: every key a scenario may hold, its type and its valid range, and
its default. A scenario file gives any subset of it; :func:`load_scenario` merges the file over
the defaults, applies ``--set KEY=VALUE`` overrides (YAML-typed values), and checks every field,
so a mistake is one line that names the file and the dotted key. YAML is read with
``yaml.safe_load``: a scenario file is data and can never run code.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

import yaml

from heavylift.exceptions import ConfigError
from heavylift.faults import check_faults

Check = Callable[[Any], bool]


@dataclass(frozen=True)
class Field:
    """One leaf of the schema: a default, the accepted type, a range check and its wording."""

    default: Any
    kind: type | tuple[type, ...]
    check: Check | None = None
    rule: str = ""
    length: int | None = None  # for fixed-length numeric lists


def _num(default: float, check: Check | None = None, rule: str = "") -> Field:
    return Field(float(default), (int, float), check, rule)


def positive(default: float) -> Field:
    return _num(default, lambda v: v > 0, "> 0")


def non_negative(default: float) -> Field:
    return _num(default, lambda v: v >= 0, ">= 0")


def vector(default: list[float], length: int, check: Check | None = None, rule: str = "") -> Field:
    return Field([float(v) for v in default], list, check, rule, length)


PLANNER_KINDS = ("bpb", "bp", "fixed", "none")
CONTROLLER_KINDS = ("jt", "qp")
QP_SOLVERS = ("daqp", "proxqp", "quadprog")  # dense qpsolvers back-ends (heavylift.qp_controller)

SCHEMA: dict[str, Any] = {
    "name": Field("pickup", str),
    "description": Field("", str),
    "seed": Field(0, int, lambda v: v >= 0, ">= 0"),
    "robot": {
        "model": Field("", str),  # empty: the shipped robot; robot_gripper: its Table 2 gripper variant; or an MJCF path
        "mass_error_kg": _num(0.0, lambda v: abs(v) < 20, "between -20 and 20"),
    },
    "plate": {
        "radius": positive(0.25),
        "thickness": positive(0.02),
        "mass": positive(10.0),
        "rim_contacts": Field(48, int, lambda v: v >= 8, ">= 8"),
        "friction": positive(0.8),
    },
    "object": {
        "present": Field(True, bool),
        "mass": positive(20.0),
        "size": vector([0.20, 0.30, 0.20], 3, lambda v: min(v) > 0, "all > 0"),
        "x": _num(0.60),
        "y": _num(0.0),
        "z": positive(0.20),
        "friction": positive(0.6),
    },
    "planner": {
        "kind": Field("bpb", str, lambda v: v in PLANNER_KINDS, f"one of {', '.join(PLANNER_KINDS)}"),
        "u_x": positive(0.25),
        "s_x": _num(0.56),
        "k_x": positive(0.14),
        "p": positive(0.30),
        "n": positive(20.0),
        "x_fixed": _num(0.0),
        "u_z": _num(0.70),
        "l_z": _num(0.30),
        "s_z": _num(0.40),
        "k_z": positive(0.40),
        "tau": non_negative(0.5),
        "mass_compensation": Field(True, bool),
    },
    "estimator": {
        "cutoff_hz": positive(2.0),
        "tare_s": positive(1.0),
    },
    "sensor": {
        "ft_noise_std": non_negative(0.0),
        "ft_bias_z": _num(0.0),
    },
    "controller": {
        "hand_stiffness": vector([3000, 1000, 3000, 150, 150, 150], 6, lambda v: min(v) >= 0, "all >= 0"),
        "hand_damping": vector([150, 80, 150, 6, 6, 6], 6, lambda v: min(v) >= 0, "all >= 0"),
        "com_stiffness": vector([6000, 1000, 1500], 3, lambda v: min(v) >= 0, "all >= 0"),
        "com_damping": vector([600, 150, 200], 3, lambda v: min(v) >= 0, "all >= 0"),
        "joint_damping": non_negative(2.0),
        "posture_stiffness": non_negative(5.0),
        "feedforward_ramp_s": non_negative(1.0),
        # jt: eq. 8 (the paper); qp: the constrained QP whole-body controller (heavylift.qp_controller)
        "kind": Field("jt", str, lambda v: v in CONTROLLER_KINDS, f"one of {', '.join(CONTROLLER_KINDS)}"),
        "qp_solver": Field("daqp", str, lambda v: v in QP_SOLVERS, f"one of {', '.join(QP_SOLVERS)}"),
        "qp_palm_kp": non_negative(400.0),
        "qp_palm_kd": non_negative(40.0),
        "qp_palm_rot_kp": non_negative(400.0),
        "qp_palm_rot_kd": non_negative(40.0),
        "qp_com_kp": non_negative(100.0),
        "qp_com_kd": non_negative(20.0),
        "qp_posture_kp": non_negative(25.0),
        "qp_posture_kd": non_negative(10.0),
        "qp_palm_weight": non_negative(1.0),
        "qp_com_weight": vector([1.0, 1.0, 0.05], 3, lambda v: min(v) >= 0, "all >= 0"),  # x, y, z
        "qp_posture_weight": positive(1e-3),
        "qp_torque_weight": non_negative(0.0),
        "qp_zmp_margin": non_negative(0.01),
        "qp_polygon_sides": Field(32, int, lambda v: v >= 3, ">= 3"),
        "qp_horizon_s": positive(0.1),
        "qp_joint_velocity": positive(4.0),
        "qp_squeeze_deadband": non_negative(0.01),
        "qp_load_cutoff_hz": positive(30.0),
        "qp_zmp_observer_hz": non_negative(0.0),  # 0: off
        "qp_zmp_observer_limit": non_negative(0.05),
        "qp_torque_headroom": _num(0.9, lambda v: 0 < v <= 1, "in (0, 1]"),
        "qp_load_feedforward": Field("epsilon", str, lambda v: v in ("estimate", "epsilon"), "estimate or epsilon"),
    },
    "simulation": {
        "timestep": _num(0.001, lambda v: 0 < v <= 0.005, "in (0, 0.005] s"),
        "log_every": Field(1, int, lambda v: v >= 1, ">= 1"),
    },
    # joint friction of the plant and the controller's compensator (heavylift.friction)
    "friction": {
        "enabled": Field(False, bool),
        "static_pct": _num(3.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"),
        "coulomb_pct": _num(2.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"),
        "viscous_pct": _num(1.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit per rad/s"),
        "stribeck_velocity": positive(0.02),
    },
    "friction_compensation": {
        "enabled": Field(False, bool),
        "scale": _num(0.9, lambda v: 0 <= v <= 1, "in [0, 1]"),
        "velocity_band": positive(0.005),
        "torque_band": positive(0.1),
        "viscous": Field(True, bool),
    },
    "success": {
        "min_lift_m": non_negative(0.30),
        "max_tilt_deg": positive(2.0),
    },
    "tasks": Field([], list),
    # the safety layer between controller and actuators (heavylift.safety); units in SafetySettings
    "safety": {
        "enabled": Field(True, bool),
        "hold_after_fault_s": positive(3.0),
        "holding_kg": positive(2.0),
        "limits": {
            "joint_overtravel_rad": non_negative(0.05),
            "joint_velocity": positive(5.0),
            "torque_rate": positive(40.0),
            "safe_damping": non_negative(3.0),
        },
        "encoder": {
            "range_tolerance_rad": non_negative(0.3),
            "rate_max": positive(20.0),
        },
        "ft": {
            "force_range_n": positive(2500.0),
            "torque_range_nm": positive(400.0),
            "step_force_n": positive(40.0),
            "step_torque_nm": positive(20.0),
            "step_flat_force_n": positive(20.0),
            "step_flat_torque_nm": positive(10.0),
            "step_ticks": Field(10, int, lambda v: v >= 2, ">= 2"),
            "dropout_ticks": Field(5, int, lambda v: v >= 1, ">= 1"),
            "stuck_ticks": Field(50, int, lambda v: v >= 2, ">= 2"),
        },
        "balance": {
            "enabled": Field(True, bool),
            "min_margin_m": non_negative(0.03),
            "com_x_min": _num(-0.12),
            "persist_s": positive(0.25),
        },
        "slip": {
            "enabled": Field(True, bool),
            "change_fraction": _num(0.15, lambda v: 0 < v < 1, "in (0, 1)"),
            "settle_s": positive(0.5),
            "persist_s": positive(0.25),
        },
        "abort": {
            "min_move_s": positive(1.0),
            "pause_s": non_negative(0.5),
        },
    },
    # sensor faults injected into the plant (heavylift.faults): a list of mappings
    "faults": Field([], list),
    "source": Field("", str),  # filled in by load_scenario: where the scenario came from
}

SEGMENT_KEYS = {"phase", "left", "right", "frame", "move", "hold", "raise", "circle", "feedforward", "grip"}
#: Values of a task segment's ``grip`` key: the gripper command from the segment's start on.
GRIP_COMMANDS = ("open", "close")


def shipped_scenarios() -> dict[str, Path]:
    """Names and paths of the scenarios shipped inside the package."""
    folder = Path(str(resources.files("heavylift") / "scenarios"))
    return {p.stem: p for p in sorted(folder.glob("*.yaml"))}


def _defaults(schema: dict[str, Any]) -> dict[str, Any]:
    return {k: (_defaults(v) if isinstance(v, dict) else copy.deepcopy(v.default)) for k, v in schema.items()}


#: A number in scientific notation that YAML 1.1 (PyYAML) reads as text: 1e6, 2.5E-3 (no dot or no sign).
_SCIENTIFIC = re.compile(r"[-+]?(\d+\.?\d*|\.\d+)[eE][-+]?\d+")


def _as_number(value: Any) -> Any:
    """``value``, or the float it spells if it is scientific notation that YAML left as a string."""
    if isinstance(value, str) and _SCIENTIFIC.fullmatch(value.strip()):
        return float(value)
    return value


def _check_leaf(where: str, key: str, spec: Field, value: Any) -> Any:
    def fail(why: str) -> ConfigError:
        return ConfigError(f"{where}: {key}: {why}, got {value!r}")

    if spec.kind == (int, float) or (spec.kind is list and spec.length is not None):
        value = [_as_number(v) for v in value] if isinstance(value, list) else _as_number(value)
    if spec.kind == (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail("must be a number")
        value = float(value)
        if not math.isfinite(value):
            raise fail("must be finite")
    elif spec.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise fail("must be a whole number")
    elif spec.kind is bool:
        if not isinstance(value, bool):
            raise fail("must be true or false")
    elif spec.kind is str:
        if not isinstance(value, str):
            raise fail("must be a string")
    elif spec.kind is list and spec.length is not None:
        if (not isinstance(value, list) or len(value) != spec.length
                or any(isinstance(v, bool) or not isinstance(v, (int, float)) for v in value)):
            raise fail(f"must be a list of {spec.length} numbers")
        value = [float(v) for v in value]
        if not all(math.isfinite(v) for v in value):
            raise fail("must be finite")
    elif spec.kind is list and not isinstance(value, list):
        raise fail("must be a list")
    if spec.check is not None and not spec.check(value):
        raise fail(f"must be {spec.rule}")
    return value


def _validate(where: str, schema: dict[str, Any], data: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ConfigError(f"{where}: {prefix.rstrip('.') or 'the file'} must be a mapping of keys to values")
    out: dict[str, Any] = {}
    for key, value in data.items():
        dotted = f"{prefix}{key}"
        if key not in schema:
            known = ", ".join(sorted(f"{prefix}{k}" for k in schema))
            raise ConfigError(f"{where}: unknown key '{dotted}' (known here: {known})")
        spec = schema[key]
        if isinstance(spec, dict):
            out[key] = _validate(where, spec, value, dotted + ".")
        else:
            out[key] = _check_leaf(where, dotted, spec, value)
    return out


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    merged = copy.deepcopy(base)
    for key, value in over.items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key] = _merge(merged[key], value)
        else:
            merged[key] = copy.deepcopy(value)
    return merged


def parse_override(text: str) -> tuple[list[str], Any]:
    """Split ``KEY=VALUE`` into the dotted key path and the YAML-typed value."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected KEY=VALUE, e.g. object.mass=25")
    key, raw = text.split("=", 1)
    key = key.strip()
    if not key:
        raise ConfigError(f"--set {text!r}: the key is empty")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError:
        raise ConfigError(f"--set {key}: cannot read the value {raw!r}") from None
    return key.split("."), value


def _nested(path: list[str], value: Any) -> dict[str, Any]:
    out: dict[str, Any] = {path[-1]: value}
    for part in reversed(path[:-1]):
        out = {part: out}
    return out


def _check_tasks(where: str, tasks: list[Any]) -> None:
    for i, seg in enumerate(tasks):
        key = f"tasks[{i}]"
        if not isinstance(seg, dict):
            raise ConfigError(f"{where}: {key} must be a mapping (phase, left, right, move, hold, ...)")
        unknown = set(seg) - SEGMENT_KEYS
        if unknown:
            raise ConfigError(f"{where}: unknown key '{key}.{sorted(unknown)[0]}' (known: {', '.join(sorted(SEGMENT_KEYS))})")
        if not isinstance(seg.get("phase"), str):
            raise ConfigError(f"{where}: {key}.phase must be a string")
        for name in ("left", "right"):
            if name in seg:
                _check_leaf(where, f"{key}.{name}", vector([0, 0, 0], 3), seg[name])
        for name in ("move", "hold", "raise"):
            if name in seg:
                _check_leaf(where, f"{key}.{name}", non_negative(0), seg[name])
        if not isinstance(seg.get("feedforward", False), bool):
            raise ConfigError(f"{where}: {key}.feedforward must be true or false")
        if seg.get("frame", "world") not in ("world", "object"):
            raise ConfigError(f"{where}: {key}.frame must be 'world' or 'object', got {seg['frame']!r}")
        if "circle" in seg:
            circle = seg["circle"]
            if not isinstance(circle, dict) or set(circle) - {"x", "z", "diameter", "period", "turns", "y", "ramp"}:
                raise ConfigError(f"{where}: {key}.circle must map x, z, diameter, period, turns, y (and optional ramp) to numbers")
            for name, value in circle.items():
                _check_leaf(where, f"{key}.circle.{name}", non_negative(0) if name == "ramp" else _num(0), value)


def _check_grip_and_friction(where: str, config: dict[str, Any]) -> None:
    """The gripper commands of the task list and the friction section's cross-field rule."""
    for i, seg in enumerate(config["tasks"]):
        if "grip" in seg and seg["grip"] not in GRIP_COMMANDS:
            raise ConfigError(f"{where}: tasks[{i}].grip must be one of {', '.join(GRIP_COMMANDS)}, got {seg['grip']!r}")
    friction = config["friction"]
    if friction["coulomb_pct"] > friction["static_pct"]:
        raise ConfigError(f"{where}: friction.coulomb_pct ({friction['coulomb_pct']}) must not exceed "
                          f"friction.static_pct ({friction['static_pct']}): a joint cannot slip harder than it sticks")


def read_yaml_file(path: Path, what: str = "file") -> Any:
    """Safe-load a YAML file; every failure is one :class:`ConfigError` line naming the file."""
    try:
        return yaml.safe_load(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ConfigError(f"{path}: cannot read: {err}") from None
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        at = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        raise ConfigError(f"{path}: not valid YAML{at}: {getattr(err, 'problem', err)}") from None


def load_scenario(
    scenario: str | Path,
    overrides: list[str] | tuple[str, ...] = (),
    planner: str | None = None,
    seed: int | None = None,
) -> dict[str, Any]:
    """Resolve a scenario (shipped name or YAML path) into a complete, validated config dict."""
    shipped = shipped_scenarios()
    path = shipped.get(str(scenario)) or Path(scenario)
    if not path.is_file():
        names = ", ".join(shipped) or "none"
        raise ConfigError(f"{scenario}: no such scenario file and not a shipped scenario (shipped: {names})")
    data = read_yaml_file(path, "scenario file")
    where = str(path)
    config = _merge(_defaults(SCHEMA), _validate(where, SCHEMA, data if data is not None else {}))
    for text in overrides:
        keys, value = parse_override(text)
        config = _merge(config, _validate(f"--set {'.'.join(keys)}", SCHEMA, _nested(keys, value)))
        if keys == ["faults"]:  # name the override, not the file, when its list is wrong
            check_faults("--set faults", value)
        elif keys == ["tasks"]:
            _check_tasks("--set tasks", value)
    if planner is not None:
        config = _merge(config, _validate("--planner", SCHEMA, {"planner": {"kind": planner}}))
    if seed is not None:
        config = _merge(config, _validate("--seed", SCHEMA, {"seed": seed}))
    _check_tasks(where, config["tasks"])
    check_faults(where, config["faults"])
    _check_grip_and_friction(where, config)
    if not config["tasks"]:
        raise ConfigError(f"{where}: tasks: the scenario needs at least one task segment")
    planner_cfg = config["planner"]
    if planner_cfg["u_z"] <= planner_cfg["l_z"]:
        raise ConfigError(f"{where}: planner.u_z must be > planner.l_z, got {planner_cfg['u_z']} <= {planner_cfg['l_z']}")
    obj = config["object"]
    if obj["present"] and obj["z"] <= obj["size"][2] / 2:
        raise ConfigError(f"{where}: object.z must leave the box above the floor (> {obj['size'][2] / 2}), got {obj['z']}")
    if config["plate"]["thickness"] >= config["plate"]["radius"]:
        raise ConfigError(f"{where}: plate.thickness must be smaller than plate.radius")
    config["source"] = str(path)
    return config
