"""The ``heavylift`` command line.

Every user mistake (bad file, field, argument or value) ends in one line on stderr naming the
culprit and exit code 2; a run that finished but failed its task exits 1. SIGINT, SIGTERM and
SIGHUP end a command alike: what it was writing is removed (staging folders, temporary files,
worker processes), one line says so, and the exit code is 128 + the signal's number.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import signal
import sys
import threading
from collections.abc import Iterator
from typing import Any, NoReturn, Sequence

from heavylift.cli.commands import COMMANDS
from heavylift.exceptions import HeavyliftError

EXIT_BAD_INPUT = 2


#: The signals that end a command cleanly (SIGINT arrives as KeyboardInterrupt).
SIGNALS = (signal.SIGTERM, signal.SIGHUP)


class Interrupted(KeyboardInterrupt):
    """Raised in the main thread by SIGTERM or SIGHUP, so every ``finally`` and cleanup runs."""

    def __init__(self, signum: int) -> None:
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


@contextlib.contextmanager
def signals_interrupt() -> Iterator[None]:
    """Turn SIGTERM and SIGHUP into :class:`Interrupted` (the first one; later ones are ignored
    while the cleanup runs). Outside the main thread (an embedding program) nothing changes."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    received: list[int] = []

    def handler(signum: int, frame: Any) -> None:
        if not received:
            received.append(signum)
            raise Interrupted(signum)

    previous = {sig: signal.signal(sig, handler) for sig in SIGNALS}
    try:
        yield
    finally:
        for sig, old in previous.items():
            signal.signal(sig, old)


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> NoReturn:  # one line and exit 2, as for every other bad input
        text = " ".join(message.split())
        if len(text) > 300:
            text = text[:299] + "…"
        print(f"{self.prog}: error: {text} (see '{self.prog} --help')", file=sys.stderr)
        sys.exit(EXIT_BAD_INPUT)


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="heavylift",
        description="Whole-body control of a dual-arm upper-body robot picking up heavy objects "
        "of unknown mass (BPB-CoM planner), simulated in MuJoCo.",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND", parser_class=_Parser)
    for name in COMMANDS:
        importlib.import_module(f"heavylift.cli.commands.{name}").register(sub)
    return parser


def _one_line(text: object, limit: int = 400) -> str:
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


def main(argv: Sequence[str] | None = None) -> int:
    with signals_interrupt():
        try:
            args = build_parser().parse_args(argv)
            return int(args.func(args))
        except HeavyliftError as err:
            print(f"heavylift: error: {_one_line(err)}", file=sys.stderr)
            return EXIT_BAD_INPUT
        except KeyboardInterrupt as err:
            signum = getattr(err, "signum", signal.SIGINT)
            print(f"heavylift: stopped by {signal.Signals(signum).name}; nothing half-written was left",
                  file=sys.stderr)
            return 128 + int(signum)
        except OSError as err:  # the machine's refusal (a full disk, a read-only folder): not a bug of the input
            from heavylift.io.outputs import describe_os_error

            where = f"{err.filename}: " if getattr(err, "filename", None) else ""
            print(f"heavylift: error: {where}{describe_os_error(err)}", file=sys.stderr)
            return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
