"""Scenario files: YAML data validated at load against a schema, with typed changes over them.

The schema is :data:`SCHEMA`: every key a scenario may hold, its type and its valid range, and
its default. A scenario file gives any subset of it; :func:`load_scenario` merges the file over
the defaults, applies changes (dotted keys to typed values: a program's mapping, or the command
line's ``--set KEY=VALUE`` read once by :mod:`heavylift.scenario.changes`), and checks every field,
so a mistake is one line that names the file (or the ``--set`` argument) and the dotted key.
YAML is read with a bounded safe loader (:mod:`heavylift.io.safe_yaml`): a scenario file is data,
can never run code, and cannot exhaust the machine.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
import math
import re
from importlib import resources
from pathlib import Path
from typing import Any

from heavylift.core.safety.faults import check_faults
from heavylift.exceptions import ConfigError, check_known_keys, excerpt, names_a_file
from heavylift.io.safe_yaml import read_yaml_file
from heavylift.scenario.changes import Change, Changes, as_changes, plain
from heavylift.scenario.controller_sections import nest_flat_keys
from heavylift.scenario.schema import SCHEMA, Field, Scenario, non_negative, number, sync_controller_sections, vector
from heavylift.scenario.segments import CIRCLE_KEYS, GRIP_COMMANDS, SEGMENT_KEYS
from heavylift.robots.spec import RobotSpec


_LOG = logging.getLogger(__name__)


def shipped_scenarios() -> dict[str, Path]:
    """Names and paths of the scenarios shipped inside the package."""
    folder = Path(str(resources.files("heavylift.scenario") / "scenarios"))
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


def _at(where: str | None, message: str) -> str:
    """``message`` prefixed with what it happened in (a file, an argument), if anything names it."""
    return f"{where}: {message}" if where else message


def _check_leaf(where: str | None, key: str, spec: Field, value: Any) -> Any:
    def fail(why: str) -> ConfigError:
        return ConfigError(_at(where, f"{key}: {why}, got {excerpt(value)}"))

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


#: (source, section) pairs whose flat keys' deprecation line was written in this process.
_DEPRECATED: set[tuple[str, str]] = set()


def _validate(where: str | None, schema: dict[str, Any], data: Any, prefix: str = "") -> dict[str, Any]:
    if not isinstance(data, dict):
        raise ConfigError(_at(where, f"{prefix.rstrip('.') or 'the file'} must be a mapping of keys to values"))
    if prefix.endswith("controller."):  # the old flat controller.qp_* keys, nested (one deprecation line)
        data = nest_flat_keys(where or "a change", data, prefix, _DEPRECATED)
    out: dict[str, Any] = {}
    for key, value in data.items():
        dotted = f"{prefix}{key}"
        if key not in schema:
            known = ", ".join(sorted(f"{prefix}{k}" for k in schema))
            raise ConfigError(_at(where, f"unknown key '{dotted}' (known here: {known})"))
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
        check_known_keys(where, key, seg, SEGMENT_KEYS)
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
                _check_leaf(where, f"{key}.circle.{name}", non_negative(0) if name == "ramp" else number(0), value)
            missing = set(CIRCLE_KEYS) - set(circle)
            if missing:
                raise ConfigError(f"{where}: {key}.circle lacks {sorted(missing)[0]}")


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


def _check_whole(where: str, config: dict[str, Any]) -> None:
    """The rules across fields of a merged config, and its physical bounds (:mod:`heavylift.scenario.bounds`,
    on the typed :class:`Scenario`)."""
    from heavylift.scenario.bounds import check_physical, support_front_edge

    _check_tasks(where, config["tasks"])
    check_faults(where, config["faults"])
    _check_grip_and_friction(where, config)
    if not config["tasks"]:
        raise ConfigError(f"{where}: tasks: the scenario needs at least one task segment")
    robot = _check_robot_spec(where, config["robot"]["spec"])  # before the support's front edge needs the robot
    check_faults(where, config["faults"], robot.joint_names, robot.name)  # the joints of this robot
    _check_model_variant(where, config, robot)
    typed = Scenario.from_dict(config)  # every field checked on its own: the bounds read the typed scenario
    planner_cfg = config["planner"]
    if planner_cfg["u_x"] is None:
        front = support_front_edge(typed)
        if planner_cfg["margin"] >= front:
            on_plate = front == config["plate"]["radius"]
            raise ConfigError(f"{where}: planner.margin ({planner_cfg['margin']} m) must be smaller than "
                              + (f"plate.radius ({config['plate']['radius']} m)" if on_plate else
                                 f"the soles' front edge x ({front:.3f} m)"))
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
    for axis, offset, extent in zip("xyz", obj["com_offset"], obj["size"]):
        if abs(offset) > extent / 2:
            raise ConfigError(f"{where}: object.com_offset {axis} ({offset} m) must lie inside the box "
                              f"(|{axis}| <= size/2 = {extent / 2:g} m)")
    if config["plate"]["thickness"] >= config["plate"]["radius"]:
        raise ConfigError(f"{where}: plate.thickness must be smaller than plate.radius")
    check_physical(where, typed)


def _check_model_variant(where: str, config: dict[str, Any], robot: RobotSpec) -> None:
    """``robot.model`` naming a shipped model variant (``robot_gripper``) must go with the robot it is
    a variant of: the variants are MJCFs of the default robot's mapping, not of any other."""
    from heavylift.core.model import DEFAULT_SPEC, SHIPPED_ROBOTS

    model = config["robot"]["model"]
    if model in SHIPPED_ROBOTS and robot.name != DEFAULT_SPEC:
        grips = [i for i, seg in enumerate(config["tasks"]) if "grip" in seg]
        need = (f"; tasks[{grips[0]}].grip needs a gripper, and the robot '{robot.name}' has none in its mapping"
                if grips else "")
        raise ConfigError(f"{where}: robot.model: '{model}' is a model of the robot '{DEFAULT_SPEC}', not of "
                          f"'{robot.name}' (robot.spec){need}")


def _check_robot_spec(where: str, spec: str) -> RobotSpec:
    """``robot.spec`` names a shipped robot profile or a valid mapping file; returns it.

    Checked by :func:`heavylift.robots.checks.load_robot_spec` (the model it names is read too).
    """
    from heavylift.exceptions import RobotSpecError
    from heavylift.robots.checks import load_robot_spec

    try:
        return load_robot_spec(spec)
    except RobotSpecError as err:
        if names_a_file(str(err)):  # the mapping's own line names its file and key: one file, not two
            raise ConfigError(str(err)) from None
        raise ConfigError(f"{where}: robot.spec ({excerpt(spec)}): {err}") from None


def _with_arguments(config: dict[str, Any], where: str, changes: tuple[Change, ...],
                    planner: str | None, seed: int | None) -> tuple[dict[str, Any], list[tuple[str, dict[str, Any]]]]:
    """``config`` with the changes, --planner and --seed applied, and the config after each."""
    steps: list[tuple[str, dict[str, Any]]] = [(where, config)]  # the config after each argument
    for change in changes:
        value = plain(change.value)
        config = _merge(config, _validate(change.value_where, SCHEMA, _nested(change.path, value)))
        if change.path == ["faults"]:  # name the change, not the file, when its list is wrong
            check_faults(change.value_where or "faults", value)
        elif change.path == ["tasks"]:
            _check_tasks(change.value_where or "tasks", value)
        steps.append((change.step_where, config))
    if planner is not None:
        config = _merge(config, _validate("--planner", SCHEMA, {"planner": {"kind": planner}}))
        steps.append((f"--planner {planner}", config))
    if seed is not None:
        config = _merge(config, _validate("--seed", SCHEMA, {"seed": seed}))
        steps.append((f"--seed {seed}", config))
    return config, steps


def is_pickup(file_data: dict[str, Any]) -> bool:
    """Whether a scenario file (its validated data) is of the pick-up family a profile's defaults fit.

    A pick-up squeezes a present box between the palms: the object is not switched off, and no task
    tracks a circle or commands a gripper (``circle`` and ``experiment`` are not pick-ups). A file
    that gives no tasks at all is one: the profile supplies them.
    """
    merged = _merge(_defaults(SCHEMA), file_data)
    tasks = merged["tasks"] if isinstance(merged["tasks"], list) else []
    return bool(merged["object"]["present"]) and not any(
        isinstance(t, dict) and ("circle" in t or "grip" in t) for t in tasks)


def _profile_layer(file_data: dict[str, Any], run_spec: str,
                   shipped_file: bool = False) -> tuple[str, dict[str, Any], bool] | None:
    """The run's robot profile's pick-up defaults as a validated layer, or None where none apply.

    Returns (where, data, swapped): ``where`` names the mapping file's ``pickup`` section, ``swapped``
    is whether the run's robot differs from the one the scenario file names (or the default robot).
    A mapping without a ``pickup:`` section has the suggested one (:mod:`heavylift.scenario.suggest`)
    in its place where the robot is swapped into a shipped scenario (``shipped_file``): a
    scenario file of the user's own is never overridden by a guess. The precise rule is
    docs/robot-mapping.md's "Pick-up defaults".
    """
    from heavylift.exceptions import RobotSpecError
    from heavylift.robots.spec import mapping_path, read_pickup_defaults

    if not is_pickup(file_data):
        return None
    try:
        source, raw = read_pickup_defaults(run_spec)
    except RobotSpecError:  # a missing or broken mapping: _check_robot_spec reports it, naming robot.spec
        return None
    file_spec = file_data.get("robot", {}).get("spec", SCHEMA["robot"]["spec"].default)
    swapped = mapping_path(file_spec) != source
    where = f"{source}: pickup"
    if not raw:  # no pickup: section: the suggested one, in place of a shipped scenario's task only
        if not (swapped and shipped_file):
            return None
        raw = _suggestion(source)
        where = f"{source}: the suggested pickup"
    layer = _validate(str(source), SCHEMA, raw, "pickup.")
    if "tasks" in layer:
        _check_tasks(where, layer["tasks"])
    return where, layer, swapped


#: Mapping files whose suggested pick-up a run has used in this process (said once each).
_SUGGESTED: set[Path] = set()


def _suggestion(source: Path) -> dict[str, Any]:
    """The ``pickup:`` section :mod:`heavylift.scenario.suggest` suggests for a mapping, said in one
    line (once per file and process); a robot that gets none is one line naming the mapping."""
    from heavylift.scenario.suggest import NoSuggestion, suggested_pickup

    try:
        suggestion = suggested_pickup(source)
    except NoSuggestion as err:
        raise ConfigError(f"{source}: pickup: missing, and no pick-up can be suggested for this robot ({err}); "
                          "give the mapping a pickup: section (docs/robot-mapping.md)") from None
    if source not in _SUGGESTED:
        _SUGGESTED.add(source)
        _LOG.warning("heavylift: %s has no pickup: section: using the suggested one (a %.1f kg box at x %.2f m, "
                     "z %.2f m; heavylift robot check %s prints it)", source, suggestion.section["object"]["mass"],
                     suggestion.section["object"]["x"], suggestion.section["object"]["z"], source)
    return copy.deepcopy(suggestion.section)


def load_scenario(
    scenario: str | Path,
    changes: Changes = (),
    planner: str | None = None,
    seed: int | None = None,
) -> Scenario:
    """Resolve a scenario (shipped name or YAML path) into a complete, validated :class:`Scenario`.

    ``changes`` go over the file, in order: a mapping of dotted keys to typed values (a sweep's,
    ``{"object.mass": 25.0}``), or :class:`heavylift.scenario.changes.Change` records (the command
    line's ``--set``, parsed once by :func:`heavylift.scenario.changes.parse_set`; a string entry is
    such an argument's text). The one place where YAML becomes typed objects: the rest of the code
    reads the Scenario's attributes (``scenario.planner.u_x``, ``scenario.tasks[0].hold``), never a mapping.
    """
    sync_controller_sections()  # a controller registered since the schema was built: its keys
    change_list = as_changes(changes)
    shipped = shipped_scenarios()
    path = shipped.get(str(scenario)) or Path(scenario)
    if not path.is_file():
        names = ", ".join(shipped) or "none"
        raise ConfigError(f"{scenario}: no such scenario file and not a shipped scenario (shipped: {names})")
    data = read_yaml_file(path, "scenario file")
    where = str(path)
    if data is None:  # not "the default task": an empty file is a mistake (a failed save, the wrong file)
        raise ConfigError(f"{where}: the file is empty (no YAML in it): a scenario names at least one field, "
                          "e.g. 'name: mine'; start from a shipped one (heavylift run pickup writes its config.yaml)")
    file_data = _validate(where, SCHEMA, data)
    config, steps = _with_arguments(_merge(_defaults(SCHEMA), file_data), where, change_list, planner, seed)
    profile = _profile_layer(file_data, config["robot"]["spec"], shipped.get(str(scenario)) == path)
    if profile is not None:  # the run's robot carries pick-up defaults: redo with them in their place
        profile_where, profile_data, swapped = profile
        base = _merge(_defaults(SCHEMA), file_data)
        if swapped:  # the file's box and targets were chosen for another robot: the profile's go over them
            base = _merge(base, profile_data)
        else:  # the file names this robot: the profile fills only what the file leaves out
            base = _merge(_merge(_defaults(SCHEMA), profile_data), file_data)
        # a rule across fields broken before any argument: the file's (it fills only what the
        # file leaves out), or the file's and the profile's together when they were swapped in
        config, steps = _with_arguments(base, f"{where} (with {profile_where})" if swapped else where,
                                        change_list, planner, seed)
    try:
        _check_whole(where, config)
    except ConfigError:
        # a rule across fields: name the argument that broke it (the file, or the first --set after
        # which the config no longer holds), not always the file
        for culprit, partial in steps:
            _check_whole(culprit, partial)
        raise
    config["source"] = str(path)
    resolved = Scenario.from_dict(config)
    if resolved.planner.u_x is None:  # the planner keeps planner.margin inside the support (eq. 1's bound)
        from heavylift.scenario.bounds import support_front_edge

        u_x = support_front_edge(resolved) - resolved.planner.margin
        resolved = dataclasses.replace(resolved, planner=dataclasses.replace(resolved.planner, u_x=u_x))
    return resolved
