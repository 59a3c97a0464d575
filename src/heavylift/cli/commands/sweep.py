"""``heavylift sweep SPEC.yaml``: a grid or random sample of closed-loop runs, into one table."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_backend_arguments(p: argparse.ArgumentParser) -> None:
    """The --workers / --ray / --out / --resume / --quiet arguments of every command that sweeps."""
    p.add_argument("--workers", type=int, default=None,
                   help="local worker processes [default: one per CPU]")
    p.add_argument("--ray", default=None, metavar="ADDRESS",
                   help="run as Ray tasks instead: 'auto' (this machine's cluster), an address "
                        "(ray://HOST:10001), or 'local' (start a private one); needs heavylift[ray]")
    p.add_argument("--resume", action="store_true",
                   help="finish a sweep in --out that was stopped: run only the points it lacks")
    p.add_argument("--quiet", action="store_true", help="no progress bar")


def default_sweep_dir(spec: str | Path) -> Path:
    """``runs/sweep-NAME`` for the spec ``.../NAME.yaml``: beside the other commands' outputs under
    ``runs/`` (relative to the working folder), not inside the tracked folder of the spec."""
    return Path("runs") / f"sweep-{Path(spec).stem}"


def _sweep(args: argparse.Namespace) -> int:
    from heavylift.io.outputs import check_output_dir
    from heavylift.studies.append_table import RESULTS_FILE
    from heavylift.studies.executor import make_backend
    from heavylift.studies.sweep import run_sweep
    from heavylift.studies.sweep_spec import load_sweep

    sweep = load_sweep(args.spec)  # every point is checked before a worker starts
    out = check_output_dir(args.out if args.out is not None else default_sweep_dir(args.spec), "sweep")
    backend = make_backend(args.workers, args.ray)
    try:
        rows = run_sweep(sweep, out, backend, resume=args.resume, progress=not args.quiet)
    finally:
        backend.close()
    ok = sum(row.get("success") == "True" for row in rows)
    print(f"{len(rows)} points of {sweep.scenario} -> {out / RESULTS_FILE} ({ok} succeeded)")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="run a grid or random sample of scenario variants into one table")
    p.add_argument("spec", help="sweep spec YAML (scenario:, grid: or random:, optional base:)")
    p.add_argument("--out", default=None, help="output folder [default: runs/sweep-NAME for NAME.yaml]")
    add_backend_arguments(p)
    p.set_defaults(func=_sweep)
