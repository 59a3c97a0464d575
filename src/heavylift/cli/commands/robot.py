"""``heavylift robot check NAME|FILE.yaml``: validate a robot mapping and print what a first run needs
(and the suggested pick-up); ``heavylift robot init MODEL --out FILE``: draft a mapping, then check it."""

from __future__ import annotations

import argparse

import numpy as np

from heavylift.exceptions import RobotSpecError
from heavylift.robots import BuiltRobot, build_robot, load_robot_spec
from heavylift.robots.envelope import reach_envelope, suggest_planner_bounds, trunk_com_range
from heavylift.robots.leg_reach import LegReach, SquatPose, leg_reach
from heavylift.scenario.schema import SCHEMA
from heavylift.scenario.suggest import MASS_MARGIN, TORQUE_SHARE

#: eq. 1's margin inside the support region and the plate's thickness: the scenario defaults
MARGIN = float(SCHEMA["planner"]["margin"].default)
PLATE_THICKNESS = float(SCHEMA["plate"]["thickness"].default)


def _range(lo: float, hi: float) -> str:
    return f"{lo:.3f} … {hi:.3f}"


def capability_report(built: BuiltRobot, margin: float = MARGIN, plate_thickness: float = PLATE_THICKNESS,
                      robot: str | None = None) -> str:
    """Reach envelope, trunk CoM range and suggested planner bounds (``heavylift.robots.envelope``)."""
    trunk = ", ".join(built.spec.trunk) or "none"
    lines = ["", "palms' reach in the sagittal plane (x forward, z up, base frame [m]; each arm over its joint "
             "ranges, self-collision ignored):", "| palm | trunk | x | z | farthest from the shoulder [m] |",
             "|---|---|---|---|---|"]
    for side in ("left", "right"):
        for with_trunk in (False, True):
            env = reach_envelope(built, side, with_trunk=with_trunk)
            radius = "—" if with_trunk else f"{env.max_radius:.3f}"
            lines.append(f"| {side} | {'moving' if with_trunk else 'at home'} | {_range(*env.x_range)} | "
                         f"{_range(*env.z_range)} | {radius} |")
    com = trunk_com_range(built)
    lines += ["", f"robot CoM at home: x = {com.home[0]:.3f} m, z = {com.home[2]:.3f} m (base frame); over the "
              f"trunk's ranges ({trunk}), arms at home: x {_range(*com.x)} m, z {_range(*com.z)} m"]
    try:
        pb = suggest_planner_bounds(built, margin, plate_thickness)
    except ValueError as err:
        raise RobotSpecError(f"{built.spec.source}: support: {err}") from None
    base = (f"the soles {pb.base_height:.3f} m below the base" if built.support.floor_z is not None
            else f"base {pb.base_height:.3f} m above the floor on a {plate_thickness} m plate")
    lines += ["", f"suggested planner bounds (margin {margin} m; {base}):",
              f"  u_x = front edge − margin = {pb.u_x:.3f} m",
              f"  l_z = {pb.l_z:.3f} m, u_z = {pb.u_z:.3f} m above the floor: the robot's lowest and highest CoM "
              f"over trunk poses keeping it {margin} m inside the support region (arms at home, no load)",
              f"  heavylift run pickup --robot {robot or built.spec.source} --set planner.u_x={pb.u_x:.3f} "
              f"--set planner.l_z={pb.l_z:.3f} --set planner.u_z={pb.u_z:.3f}"]
    return "\n".join(lines)


def check_report(built: BuiltRobot) -> str:
    """Mapped joints (range [deg], torque limit [N·m]), mass above the F/T sensor, support region."""
    spec = built.spec
    lines = [f"robot {spec.name}: {spec.description}".rstrip(": "),
             f"model: {spec.model.file}", "",
             "| # | role | joint | range [deg] | torque limit [N·m] | home [deg] |",
             "|---|---|---|---|---|---|"]
    roles = [f"left arm {i}" for i in range(len(spec.arms['left']))] + \
            [f"right arm {i}" for i in range(len(spec.arms['right']))] + \
            [f"trunk {i}" for i in range(len(spec.trunk))]
    for i, name in enumerate(built.joint_names):
        lo, hi = np.degrees(built.joint_range[i])
        lines.append(f"| {i} | {roles[i]} | {name} | {lo:.1f} … {hi:.1f} | {built.torque_limit[i]:.1f} | "
                     f"{np.degrees(built.home[i]):.1f} |")
    lines += ["", f"mapped DOF: {built.dof}",
              f"robot mass (base {spec.base} and below it in the tree): {built.mass:.3f} kg",
              f"mass above the F/T sensor(s): {built.mass_above_ft:.3f} kg",
              "palms: " + ", ".join(f"{s} on {spec.palms[s].body} at {list(spec.palms[s].pos)}"
                                     + (" with a pad" if spec.palms[s].pad else "") for s in ("left", "right"))]
    region = built.support
    if region.polygon is None:
        lines.append(f"support: plate, radius {region.radius:.3f} m (front edge x = {region.front_edge_x:.3f} m)")
    else:
        corners = " ".join(f"({x:.3f}, {y:.3f})" for x, y in region.polygon)
        lines.append(f"support: feet, {len(built.ft_sites)} F/T sensors; soles' hull {corners} [m], "
                     f"floor {region.floor_z:.3f} m below the base, front edge x = {region.front_edge_x:.3f} m")
    return "\n".join(lines)


def _non_negative(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number [m], got {text!r}") from None
    if not (value >= 0 and np.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a finite number >= 0 [m], got {text!r}")
    return value


def pickup_report(built: BuiltRobot, margin: float = MARGIN, plate_thickness: float = PLATE_THICKNESS) -> str:
    """The suggested ``pickup:`` section (:mod:`heavylift.scenario.suggest`) as YAML to paste, or why none."""
    import yaml

    from heavylift.scenario.suggest import NoSuggestion, suggest_pickup

    try:
        s = suggest_pickup(built, margin, plate_thickness)
    except NoSuggestion as err:
        return f"\nno suggested pick-up: {err}"
    own = " (the mapping has its own pickup: section, which runs use)" if built.spec.pickup else \
        " (runs of a shipped scenario with --robot use it while the mapping has no pickup: section)"
    text = yaml.safe_dump({"pickup": s.section}, sort_keys=False, default_flow_style=None, width=110)
    return (f"\nsuggested pickup: section{own}: the box at the palms' reach in front of the support, at their "
            f"home height; {s.section['object']['mass']:g} kg = {100 * MASS_MARGIN:.0f} % of the "
            f"{s.mass_limit:.2f} kg that loads '{s.limiting_joint}' to {100 * TORQUE_SHARE:.0f} % of its limit "
            f"(palms fitted to {1000 * s.fit_error:.1f} mm):\n" + text.rstrip())


def _check(args: argparse.Namespace) -> int:
    print(_check_text(args.robot, args.margin, args.plate_thickness))
    return 0


def legs_report(built: BuiltRobot, margin: float = MARGIN) -> str:
    """The legs' reach (:mod:`heavylift.robots.leg_reach`): lowest pelvis and palm heights with both
    soles flat, against the legs locked at home; empty for a mapping without ``legs:``."""
    spec = built.spec
    if not spec.legs:
        return ""
    try:
        reach = leg_reach(build_robot(spec, active_legs=True), margin)
    except ValueError as err:
        return f"\nlegs' reach: none ({err})"
    pitch = ", ".join(reach.pitch_joints[0])
    low, palm, stand = reach.lowest_pelvis, reach.lowest_palm, reach.standing
    return "\n".join([
        "", "", f"legs' reach (both legs alike over the pitch joints {pitch} and their mirror images, pelvis upright, "
        f"soles flat and level, CoM {margin} m inside the soles, arms at home; self-collision ignored; "
        "heights above the soles' plane [m], on a plate add its thickness):",
        "| legs | pelvis | lower palm | pose (pitch joints) [deg] |", "|---|---|---|---|",
        f"| locked at home | {stand.pelvis_height:.3f} | {stand.palm_height:.3f} | "
        f"{_angles(built, reach, stand)} |",
        f"| active, lowest pelvis | {low.pelvis_height:.3f} | {low.palm_height:.3f} | {_angles(built, reach, low)} |",
        f"| active, lowest palm | {palm.pelvis_height:.3f} | {palm.palm_height:.3f} | {_angles(built, reach, palm)} |",
        f"the legs lower the palms by {stand.palm_height - palm.palm_height:.3f} m"])


def _angles(built: BuiltRobot, reach: LegReach, pose: SquatPose) -> str:
    """The pose's pitch angles of the left leg [deg]."""
    names = built.spec.joint_names + built.spec.leg_joints
    return ", ".join(f"{np.degrees(pose.q[names.index(j)]):.1f}" for j in reach.pitch_joints[0])


def _check_text(robot: str, margin: float, plate_thickness: float) -> str:
    built = build_robot(load_robot_spec(robot))
    return (check_report(built) + "\n" + capability_report(built, margin, plate_thickness, robot)
            + legs_report(built, margin) + "\n" + pickup_report(built, margin, plate_thickness))


def _init(args: argparse.Namespace) -> int:
    from pathlib import Path

    from heavylift.exceptions import ConfigError
    from heavylift.io.outputs import write_atomically
    from heavylift.robots.draft import draft, guess_packages, mapping_text

    model, out = Path(args.model), Path(args.out)
    if not model.is_file():
        raise ConfigError(f"{model}: no such model file (a URDF or MJCF)")
    if out.exists() and not args.force:
        raise ConfigError(f"--out {out}: exists; heavylift does not replace it (--force to overwrite)")
    if out.exists() and not out.is_file():
        raise ConfigError(f"--out {out}: exists and is not a regular file: heavylift does not replace it")
    if not out.parent.is_dir():
        raise ConfigError(f"--out {out}: no such folder '{out.parent}'")
    packages = guess_packages(model)
    text = mapping_text(draft(model, packages), model, out, packages)
    write_atomically(out, text)
    print(f"drafted {out} from {model}: check each commented guess, then:")
    print(_check_text(str(out), MARGIN, PLATE_THICKNESS))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot", help="robot mapping tools (robot check NAME|FILE.yaml, robot init MODEL --out FILE)")
    tools = p.add_subparsers(dest="robot_command", required=True, metavar="TOOL", parser_class=type(p))
    c = tools.add_parser("check", help="validate a robot mapping and print its joints, mass and support")
    c.add_argument("robot", help="a shipped profile name (kist19, g1, talos) or a mapping YAML file")
    c.add_argument("--margin", type=_non_negative, default=MARGIN,
                   help=f"planner margin inside the support region [m] (default {MARGIN}, planner.margin)")
    c.add_argument("--plate-thickness", type=_non_negative, default=PLATE_THICKNESS,
                   help=f"plate under the base for support: plate [m] (default {PLATE_THICKNESS}, plate.thickness)")
    c.set_defaults(func=_check)
    i = tools.add_parser("init", help="draft a mapping from a URDF/MJCF's kinematic tree, then check it")
    i.add_argument("model", help="the robot's URDF or MJCF file")
    i.add_argument("--out", required=True, help="the mapping YAML to write (never replaced without --force)")
    i.add_argument("--force", action="store_true", help="replace an existing --out file")
    i.set_defaults(func=_init)
