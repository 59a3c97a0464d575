"""``heavylift export RUN_DIR``: a run's per-tick log as one Parquet or CSV table."""

from __future__ import annotations

import argparse


def _export(args: argparse.Namespace) -> int:
    from heavylift.reports.export import export_log

    path = export_log(args.run_dir, args.format, args.out, force=args.force)
    print(f"{args.run_dir} -> {path}")
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    from heavylift.reports.export import FORMATS

    p = sub.add_parser("export", help="a run's log as one table: a row per tick, a column per channel element")
    p.add_argument("run_dir", help="a run folder (heavylift run ... --out RUN_DIR)")
    p.add_argument("--format", choices=FORMATS, default="parquet", help="file format [default: parquet]")
    p.add_argument("--out", default=None, metavar="FILE", help="file to write [default: RUN_DIR/log.FORMAT]")
    p.add_argument("--force", action="store_true", help="replace FILE if it exists")
    p.set_defaults(func=_export)
