"""``heavylift robots``: the shipped robot profiles (name, model source, mapped DOF, masses, support)."""

from __future__ import annotations

import argparse

from heavylift.exceptions import HeavyliftError
from heavylift.robots import build_robot, load_robot_spec, shipped_profiles


def profiles_table() -> str:
    """Markdown table of the shipped profiles; a profile whose model is not installed says so."""
    rows = ["| name | source | mapped DOF | mass [kg] | above the F/T [kg] | support |",
            "|---|---|---|---|---|---|"]
    for name in shipped_profiles():
        try:
            spec = load_robot_spec(name)
            built = build_robot(spec)
        except HeavyliftError as err:
            rows.append(f"| {name} | unavailable: {err} | | | | |")
            continue
        src = (f"{spec.model.package}: {spec.model.path}" if spec.model.package
               else spec.model.file.name)
        support = spec.support.kind + (f" r={spec.support.radius:g} m" if spec.support.kind == "plate" else "")
        rows.append(f"| {name} | {src} | {spec.dof} | {built.mass:.2f} | {built.mass_above_ft:.2f} | {support} |")
    return "\n".join(rows)


def _run(args: argparse.Namespace) -> int:
    print(profiles_table())
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("robots", help="list the shipped robot profiles")
    p.set_defaults(func=_run)
