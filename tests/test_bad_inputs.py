"""The probe of bad and hostile inputs (``tests/bad_inputs.py``): every one is handled.

Each case runs ``heavylift.cli.main`` in-process in a fresh working folder holding the user's
own files, and must: exit 2, print at most two lines on stderr and no traceback, start no
simulation (the work functions are replaced by tripwires), and leave every file and folder
exactly as it was (nothing created, nothing changed, nothing removed).
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

import pytest

from bad_inputs import CASES, FIXTURES, USER_FILES
from heavylift.cli import main


def _write(root: Path, files: dict[str, str | bytes]) -> None:
    for name, content in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")


def snapshot(root: Path) -> dict[str, tuple[str, int, str]]:
    """Every path under ``root``: its type, mode and content hash (files), for before/after."""
    out = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = Path(folder) / name
            rel = str(path.relative_to(root))
            st = path.lstat()
            digest = hashlib.sha256(path.read_bytes()).hexdigest() if path.is_file() else ""
            out[rel] = ("dir" if path.is_dir() else "file", st.st_mode, digest)
    return out


class _SimulationStarted(AssertionError):
    pass


def _tripwire(*args, **kwargs):
    raise _SimulationStarted("a bad input reached the work: it must be refused before any simulation")


@pytest.fixture
def tripwires(monkeypatch):
    import heavylift.benchmark
    import heavylift.fault_matrix
    import heavylift.runs
    import heavylift.simulation
    import heavylift.sweep

    monkeypatch.setattr(heavylift.simulation, "run_scenario", _tripwire)
    monkeypatch.setattr(heavylift.runs, "run_scenario", _tripwire)
    monkeypatch.setattr(heavylift.fault_matrix, "run_matrix", _tripwire)
    monkeypatch.setattr(heavylift.benchmark, "measure_loop", _tripwire)
    monkeypatch.setattr(heavylift.sweep.ProcessBackend, "map_unordered", _tripwire)
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)


def test_the_probe_is_large_and_its_ids_unique():
    ids = [c[0] for c in CASES]
    assert len(CASES) >= 150
    assert len(set(ids)) == len(ids)
    commands = {argv[0] for _, argv, _ in CASES if argv}
    assert commands >= {"run", "compare", "plot", "render", "sweep", "chart", "tune", "faults", "bench", "model", "view"}


@pytest.mark.parametrize("argv, fixtures", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_a_bad_input_is_one_line_and_exit_2_and_touches_nothing(argv, fixtures, tmp_path, monkeypatch, capsys,
                                                                tripwires):
    _write(tmp_path, USER_FILES)
    _write(tmp_path, {name: FIXTURES[name] for name in fixtures})
    monkeypatch.chdir(tmp_path)
    before = snapshot(tmp_path)
    try:
        code = main(argv)
    except SystemExit as exit_:  # argparse
        code = exit_.code
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert code == 2, f"exit {code}, stderr: {err[:500]}"
    assert 1 <= len(lines) <= 2, err[:2000]
    assert "Traceback" not in err
    assert len(err) < 1000, "an error message echoes too much of a bad value"
    assert snapshot(tmp_path) == before, "a bad input created, changed or removed a file"
