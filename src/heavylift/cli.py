"""The ``heavylift`` command line.

Every user mistake (bad file, field, argument or value) ends in one line on stderr naming the
culprit and exit code 2; a run that finished but failed its task exits 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from typing import Sequence

from heavylift.commands import COMMANDS
from heavylift.exceptions import HeavyliftError

EXIT_BAD_INPUT = 2


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line and exit 2, as for every other bad input
        self.print_usage(sys.stderr)
        print(f"heavylift: error: {message}", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="heavylift",
        description="Whole-body control of a dual-arm upper-body robot picking up heavy objects "
        "of unknown mass (BPB-CoM planner), simulated in MuJoCo.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"heavylift.commands.{name}").register(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args))
    except HeavyliftError as err:
        print(f"heavylift: error: {err}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("heavylift: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
