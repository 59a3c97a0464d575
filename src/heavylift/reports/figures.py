"""Writing figures: every PNG goes through a temporary file, so no half-written image is left."""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def save_atomically(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG at ``path`` through a temporary file in the same folder.

    A crash mid-write must not leave a truncated PNG under the final name
    (:func:`heavylift.io.outputs.atomic_file`; the PNG gets the usual umask permissions).
    """
    from heavylift.io.outputs import atomic_file

    with atomic_file(path, binary=True) as tmp:
        FigureCanvasAgg(fig).print_png(tmp)
    return Path(path)
