"""A read-only folder for tests, even as root (who ignores mode bits): a read-only bind mount in a
private mount namespace. Used by the output-location and render tests."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest


def read_only_prefix(folder: Path) -> list[str]:
    """A command prefix under which ``folder`` (with its contents) cannot be written.

    Not root: the folder's mode is enough. Root: ``unshare -m`` remounts it read-only for the
    command alone; where that is not allowed the test is skipped.
    """
    folder.chmod(0o555)
    if os.geteuid() != 0:
        return []
    script = f"mount --bind {folder} {folder} && mount -o remount,bind,ro {folder}"
    if shutil.which("unshare") is None or subprocess.run(["unshare", "-m", "sh", "-c", script],
                                                         capture_output=True).returncode != 0:
        pytest.skip("running as root without mount namespaces: a read-only folder cannot be made")
    return ["unshare", "-m", "sh", "-c", script + ' && exec "$0" "$@"']
