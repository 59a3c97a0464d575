"""Scenario files: YAML data validated at load against a schema, with ``--set`` overrides.

The schema is :data:`SCHEMA`: every key a scenario may hold, its type and its valid range, and
its default. A scenario file gives any subset of it; :func:`load_scenario` merges the file over
the defaults, applies ``--set KEY=VALUE`` overrides (YAML-typed values), and checks every field,
so a mistake is one line that names the file (or the ``--set`` argument) and the dotted key.
YAML is read with a bounded safe loader (:mod:`heavylift.safe_yaml`): a scenario file is data,
can never run code, and cannot exhaust the machine.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any, Callable

from heavylift.exceptions import ConfigError, excerpt
from heavylift.faults import check_faults
from heavylift.safe_yaml import MAX_DOCUMENT_BYTES, load_yaml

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


def up_to(default: float, hi: float, unit: str = "") -> Field:
    """A number in (0, hi]: the upper bound is what a physical run can have (README, "Bounds")."""
    return _num(default, lambda v: 0 < v <= hi, f"in (0, {hi:g}]{unit}")


def between(default: float, lo: float, hi: float, unit: str = "") -> Field:
    return _num(default, lambda v: lo <= v <= hi, f"in [{lo:g}, {hi:g}]{unit}")


def gains(default: list[float], hi: float) -> Field:
    return vector(default, len(default), lambda v: min(v) >= 0 and max(v) <= hi, f"all in [0, {hi:g}]")


#: A scenario name becomes a folder name (runs/NAME-PLANNER-seedN): one path component, no more.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def _single_folder_name(name: str) -> bool:
    return bool(NAME_PATTERN.fullmatch(name)) and ".." not in name


PLANNER_KINDS = ("bpb", "bp", "fixed", "none")
CONTROLLER_KINDS = ("jt", "qp")
QP_SOLVERS = ("daqp", "proxqp", "quadprog")  # dense qpsolvers back-ends (heavylift.qp_controller)

SCHEMA: dict[str, Any] = {
    "name": Field("pickup", str, _single_folder_name,
                  "a single folder name: 1-64 letters, digits, '.', '_' or '-' (no '/', no '..')"),
    "description": Field("", str),
    "seed": Field(0, int, lambda v: 0 <= v < 2**32, "in [0, 2**32)"),
    "robot": {
        # empty: the shipped robot; robot_gripper: its Table 2 gripper variant; or an MJCF path
        "model": Field("", str),
        "mass_error_kg": _num(0.0, lambda v: abs(v) < 20, "between -20 and 20"),
    },
    "plate": {
        "radius": between(0.25, 0.05, 2.0, " m"),
        "thickness": between(0.02, 0.002, 0.5, " m"),
        "mass": between(10.0, 0.1, 1000.0, " kg"),
        "rim_contacts": Field(48, int, lambda v: 8 <= v <= 512, "in [8, 512]"),
        "friction": between(0.8, 0.01, 10.0),
    },
    "object": {
        "present": Field(True, bool),
        "mass": between(20.0, 0.01, 1000.0, " kg"),
        "size": vector([0.20, 0.30, 0.20], 3, lambda v: min(v) >= 0.01 and max(v) <= 2, "all in [0.01, 2] m"),
        "x": between(0.60, -20.0, 20.0, " m (and within the arms' reach)"),
        "y": between(0.0, -20.0, 20.0, " m (and within the arms' reach)"),
        "z": up_to(0.20, 5.0, " m"),
        "friction": between(0.6, 0.01, 10.0),
    },
    "planner": {
        "kind": Field("bpb", str, lambda v: v in PLANNER_KINDS, f"one of {', '.join(PLANNER_KINDS)}"),
        # eq. 1's bound; omitted: the plate radius less planner.margin (resolved by load_scenario)
        "u_x": Field(None, (int, float), lambda v: 0 < v <= 5.0, "in (0, 5] m"),
        "margin": between(0.02, 0.0, 1.0, " m"),
        "s_x": between(0.56, -5.0, 5.0, " m"),
        "k_x": up_to(0.14, 5.0, " m"),
        "p": up_to(0.30, 10.0),
        "n": up_to(20.0, 1000.0),
        "x_fixed": between(0.0, -5.0, 5.0, " m"),
        "u_z": between(0.70, -5.0, 5.0, " m"),
        "l_z": between(0.30, -5.0, 5.0, " m"),
        "s_z": between(0.40, -5.0, 5.0, " m"),
        "k_z": up_to(0.40, 5.0, " m"),
        "tau": between(0.5, 0.0, 60.0, " s"),
        "mass_compensation": Field(True, bool),
    },
    "estimator": {
        "cutoff_hz": up_to(2.0, 500.0, " Hz (and below half the control rate)"),
        "tare_s": up_to(1.0, 60.0, " s"),
    },
    "sensor": {
        "ft_noise_std": between(0.0, 0.0, 1000.0, " N"),
        "ft_bias_z": between(0.0, -10000.0, 10000.0, " N"),
    },
    "controller": {
        "hand_stiffness": gains([3000, 1000, 3000, 150, 150, 150], 1e6),
        "hand_damping": gains([150, 80, 150, 6, 6, 6], 1e5),
        "com_stiffness": gains([6000, 1000, 1500], 1e6),
        "com_damping": gains([600, 150, 200], 1e5),
        "joint_damping": between(2.0, 0.0, 1000.0, " N·m·s/rad"),
        "posture_stiffness": between(5.0, 0.0, 1e4, " N·m/rad"),
        "feedforward_ramp_s": between(1.0, 0.0, 60.0, " s"),
        # jt: eq. 8 (the paper); qp: the constrained QP whole-body controller (heavylift.qp_controller)
        "kind": Field("jt", str, lambda v: v in CONTROLLER_KINDS, f"one of {', '.join(CONTROLLER_KINDS)}"),
        "qp_solver": Field("daqp", str, lambda v: v in QP_SOLVERS, f"one of {', '.join(QP_SOLVERS)}"),
        "qp_palm_kp": between(400.0, 0.0, 1e5, " 1/s²"),
        "qp_palm_kd": between(40.0, 0.0, 1e4, " 1/s"),
        "qp_palm_rot_kp": between(400.0, 0.0, 1e5, " 1/s²"),
        "qp_palm_rot_kd": between(40.0, 0.0, 1e4, " 1/s"),
        "qp_com_kp": between(100.0, 0.0, 1e5, " 1/s²"),
        "qp_com_kd": between(20.0, 0.0, 1e4, " 1/s"),
        "qp_posture_kp": between(25.0, 0.0, 1e5, " 1/s²"),
        "qp_posture_kd": between(10.0, 0.0, 1e4, " 1/s"),
        "qp_palm_weight": between(1.0, 0.0, 1e6),
        "qp_com_weight": vector([1.0, 1.0, 0.05], 3, lambda v: min(v) >= 0 and max(v) <= 1e6,
                                "all in [0, 1e+06]"),  # x, y, z
        "qp_posture_weight": up_to(1e-3, 1e6),
        "qp_torque_weight": between(0.0, 0.0, 1e6),
        "qp_zmp_margin": between(0.01, 0.0, 1.0, " m"),
        "qp_polygon_sides": Field(32, int, lambda v: 3 <= v <= 256, "in [3, 256]"),
        "qp_horizon_s": up_to(0.1, 10.0, " s"),
        "qp_joint_velocity": up_to(4.0, 100.0, " rad/s"),
        "qp_squeeze_deadband": between(0.01, 0.0, 1.0, " m"),
        "qp_load_cutoff_hz": up_to(30.0, 500.0, " Hz"),
        "qp_zmp_observer_hz": between(0.0, 0.0, 500.0, " Hz"),  # 0: off
        "qp_zmp_observer_limit": between(0.05, 0.0, 1.0, " m"),
        "qp_torque_headroom": _num(0.9, lambda v: 0 < v <= 1, "in (0, 1]"),
        "qp_load_feedforward": Field("epsilon", str, lambda v: v in ("estimate", "epsilon"), "estimate or epsilon"),
    },
    "simulation": {
        "timestep": between(0.001, 0.0001, 0.005, " s"),
        "log_every": Field(1, int, lambda v: 1 <= v <= 1000, "in [1, 1000]"),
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
        "target_tolerance_m": up_to(0.05, 1.0, " m"),  # the object's centre this close to its last lift target
        "min_lift_m": between(0.0, 0.0, 5.0, " m"),  # an optional extra rule (0: none): the object rose this much
        "max_tilt_deg": up_to(2.0, 90.0, " deg"),
        "max_rim_lift_mm": up_to(1.0, 100.0, " mm"),  # the plate's rim left the floor by more: "rocked"
    },
    "tasks": Field([], list),
    # the safety layer between controller and actuators (heavylift.safety); units in SafetySettings
    "safety": {
        "enabled": Field(True, bool),
        "hold_after_fault_s": up_to(3.0, 600.0, " s"),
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
            # a step while grasping or lifting that the palm spring forces follow is a load, not a bias
            "step_load_window_s": up_to(0.3, 10.0, " s"),
            "step_load_fraction": _num(0.5, lambda v: 0 < v <= 1, "in (0, 1]"),
        },
        "balance": {
            "enabled": Field(True, bool),
            "min_margin_m": non_negative(0.03),
            "com_x_min": _num(-0.12),
            "persist_s": positive(0.25),
            # the measured (F/T) ZMP watched during the motion: slow, pause, resume, abort
            "zmp_watch": Field(True, bool),
            "zmp_filter_s": up_to(0.02, 5.0, " s"),
            "zmp_slow_margin_m": between(0.025, 0.0, 1.0, " m"),
            "zmp_pause_margin_m": between(0.015, 0.0, 1.0, " m"),
            "zmp_abort_margin_m": between(0.0, -1.0, 1.0, " m"),
            "pause_max_s": up_to(3.0, 600.0, " s"),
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
        return ConfigError(f"{where}: {key}: {why}, got {excerpt(value)}")

    if spec.kind == (int, float) or (spec.kind is list and spec.length is not None):
        value = [_as_number(v) for v in value] if isinstance(value, list) else _as_number(value)
    if spec.kind == (int, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise fail("must be a number")
        try:
            value = float(value)
        except OverflowError:
            raise fail("must be finite") from None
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
        try:
            value = [float(v) for v in value]
        except OverflowError:
            raise fail("must be finite") from None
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


#: Longest ``--set`` value [characters]: a value, not a document.
MAX_OVERRIDE_CHARS = 10_000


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
            raise ConfigError(f"{where}: unknown key '{key}.{sorted(map(str, unknown))[0]}' "
                              f"(known: {', '.join(sorted(SEGMENT_KEYS))})")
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
            raise ConfigError(f"{where}: {key}.frame must be 'world' or 'object', got {excerpt(seg['frame'])}")
        if "circle" in seg:
            circle = seg["circle"]
            if not isinstance(circle, dict) or set(circle) - {"x", "z", "diameter", "period", "turns", "y", "ramp"}:
                raise ConfigError(f"{where}: {key}.circle must map x, z, diameter, period, turns, y "
                                  "(and optional ramp) to numbers")
            for name, value in circle.items():
                _check_leaf(where, f"{key}.circle.{name}", non_negative(0) if name == "ramp" else _num(0), value)


def _check_grip_and_friction(where: str, config: dict[str, Any]) -> None:
    """The gripper commands of the task list and the friction section's cross-field rule."""
    for i, seg in enumerate(config["tasks"]):
        if "grip" in seg and seg["grip"] not in GRIP_COMMANDS:
            raise ConfigError(f"{where}: tasks[{i}].grip must be one of {', '.join(GRIP_COMMANDS)}, "
                              f"got {excerpt(seg['grip'])}")
    friction = config["friction"]
    if friction["coulomb_pct"] > friction["static_pct"]:
        raise ConfigError(f"{where}: friction.coulomb_pct ({friction['coulomb_pct']}) must not exceed "
                          f"friction.static_pct ({friction['static_pct']}): a joint cannot slip harder than it sticks")


def read_yaml_file(path: Path, what: str = "file") -> Any:
    """Safe-load a YAML file within :mod:`heavylift.safe_yaml`'s bounds; every failure is one
    :class:`ConfigError` line naming the file."""
    path = Path(path)
    try:
        if not path.is_file():
            raise FileNotFoundError
        if path.stat().st_size > MAX_DOCUMENT_BYTES:
            raise ConfigError(f"{path}: larger than {MAX_DOCUMENT_BYTES // 1000} kB: not a {what}")
        text = path.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such {what}") from None
    except UnicodeDecodeError as err:
        raise ConfigError(f"{path}: not UTF-8 text (byte {err.start}): not a {what}") from None
    except OSError as err:
        raise ConfigError(f"{path}: cannot read: {err.strerror or err}") from None
    return load_yaml(text, str(path))


def _check_whole(where: str, config: dict[str, Any]) -> None:
    """The rules across fields of a merged config, and its physical bounds (:mod:`heavylift.bounds`)."""
    from heavylift.bounds import check_physical

    _check_tasks(where, config["tasks"])
    check_faults(where, config["faults"])
    _check_grip_and_friction(where, config)
    if not config["tasks"]:
        raise ConfigError(f"{where}: tasks: the scenario needs at least one task segment")
    planner_cfg = config["planner"]
    if planner_cfg["u_x"] is None and planner_cfg["margin"] >= config["plate"]["radius"]:
        raise ConfigError(f"{where}: planner.margin ({planner_cfg['margin']} m) must be smaller than "
                          f"plate.radius ({config['plate']['radius']} m)")
    balance = config["safety"]["balance"]
    if not balance["zmp_abort_margin_m"] < balance["zmp_pause_margin_m"] <= balance["zmp_slow_margin_m"]:
        raise ConfigError(f"{where}: safety.balance needs zmp_abort_margin_m < zmp_pause_margin_m <= "
                          f"zmp_slow_margin_m, got {balance['zmp_abort_margin_m']}, "
                          f"{balance['zmp_pause_margin_m']}, {balance['zmp_slow_margin_m']}")
    if planner_cfg["u_z"] <= planner_cfg["l_z"]:
        raise ConfigError(f"{where}: planner.u_z must be > planner.l_z, "
                          f"got {planner_cfg['u_z']} <= {planner_cfg['l_z']}")
    obj = config["object"]
    if obj["present"] and obj["z"] <= obj["size"][2] / 2:
        raise ConfigError(f"{where}: object.z must leave the box above the floor (> {obj['size'][2] / 2}), "
                          f"got {obj['z']}")
    if config["plate"]["thickness"] >= config["plate"]["radius"]:
        raise ConfigError(f"{where}: plate.thickness must be smaller than plate.radius")
    check_physical(where, config)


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
    steps: list[tuple[str, dict[str, Any]]] = [(where, config)]  # the config after each argument
    for text in overrides:
        keys, value = parse_override(text)
        config = _merge(config, _validate(f"--set {'.'.join(keys)}", SCHEMA, _nested(keys, value)))
        if keys == ["faults"]:  # name the override, not the file, when its list is wrong
            check_faults("--set faults", value)
        elif keys == ["tasks"]:
            _check_tasks("--set tasks", value)
        steps.append((f"--set {text if len(text) <= 80 else text[:79] + '…'}", config))
    if planner is not None:
        config = _merge(config, _validate("--planner", SCHEMA, {"planner": {"kind": planner}}))
        steps.append((f"--planner {planner}", config))
    if seed is not None:
        config = _merge(config, _validate("--seed", SCHEMA, {"seed": seed}))
        steps.append((f"--seed {seed}", config))
    try:
        _check_whole(where, config)
    except ConfigError:
        # a rule across fields: name the argument that broke it (the file, or the first --set after
        # which the config no longer holds), not always the file
        for culprit, partial in steps:
            _check_whole(culprit, partial)
        raise
    planner_cfg = config["planner"]
    if planner_cfg["u_x"] is None:  # the planner keeps planner.margin inside the plate (eq. 1's bound)
        planner_cfg["u_x"] = config["plate"]["radius"] - planner_cfg["margin"]
    config["source"] = str(path)
    return config
