"""Writing figures: every PNG goes through a temporary file, so no half-written image is left."""

from __future__ import annotations

import os
import secrets
from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure


def save_atomically(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG at ``path`` through a temporary file in the same folder.

    A crash mid-write must not leave a truncated PNG under the final name. The temporary is
    opened with plain ``open`` (not mkstemp) so the PNG gets the usual umask permissions.
    """
    tmp_path = path.with_name(f".{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
    try:
        with open(tmp_path, "xb") as tmp:
            FigureCanvasAgg(fig).print_png(tmp)
        os.replace(tmp_path, path)
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        raise
    return path
