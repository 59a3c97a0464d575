"""``heavylift render RUN_DIR``: the video and Fig. 6 snapshot strip of a run, replayed from its log."""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path
from typing import Any


class _FrameBar:
    """A tqdm bar over the video's frames, opened at the first frame (when their number is known)."""

    def __init__(self) -> None:
        self._bar: Any = None

    def __call__(self, done: int, total: int) -> None:
        if self._bar is None:
            from tqdm import tqdm

            # off automatically when stderr is not a terminal
            self._bar = tqdm(total=total, desc="video", unit="frame", leave=False, disable=None, mininterval=0.25)
        self._bar.update(done - self._bar.n)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()


def _render(args: argparse.Namespace) -> int:
    from heavylift.reports.render import RenderSettings, render_run
    from heavylift.reports.html import summary_missing, write_report

    settings = RenderSettings(width=args.width, height=args.height, fps=args.fps)
    bar = _FrameBar()
    start = time.perf_counter()
    try:
        paths = render_run(Path(args.run_dir), settings, video=not args.no_video,
                           progress=None if args.quiet else bar)
    finally:
        bar.close()
    paths.append(write_report(Path(args.run_dir)))
    for path in paths:
        print(path)
    missing = summary_missing(Path(args.run_dir))
    if missing is not None:
        print(f"heavylift: warning: {args.run_dir}: {missing}: report.html has no summary", file=sys.stderr)
    print(f"rendered in {time.perf_counter() - start:.1f} s", file=sys.stderr)
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("render", help="replay a run folder's log offscreen: video.mp4, snapshots.png, report.html")
    p.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written by 'heavylift run'")
    p.add_argument("--width", type=int, default=640, help="video width, a multiple of 16 [px] (default 640)")
    p.add_argument("--height", type=int, default=368, help="video height, a multiple of 16 [px] (default 368)")
    p.add_argument("--fps", type=float, default=30.0, help="video frames per simulated second (default 30)")
    p.add_argument("--no-video", action="store_true", help="only the snapshot strip (a few seconds)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=_render)
