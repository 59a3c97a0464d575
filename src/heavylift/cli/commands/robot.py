"""``heavylift robot check NAME|FILE.yaml``: validate a robot mapping and print what a first run needs."""

from __future__ import annotations

import argparse

import numpy as np

from heavylift.robots import BuiltRobot, build_robot, load_robot_spec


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


def _check(args: argparse.Namespace) -> int:
    print(check_report(build_robot(load_robot_spec(args.robot))))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robot", help="robot mapping tools (robot check NAME|FILE.yaml)")
    tools = p.add_subparsers(dest="robot_command", required=True, metavar="TOOL", parser_class=type(p))
    c = tools.add_parser("check", help="validate a robot mapping and print its joints, mass and support")
    c.add_argument("robot", help="a shipped profile name (kist19, g1, talos) or a mapping YAML file")
    c.set_defaults(func=_check)
