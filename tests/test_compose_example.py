"""examples/compose_controller.py (issue 15 item 8): the controller composed by hand lifts a box it
was never told the mass of, with the ZMP inside the plate, and stays a short example."""

from __future__ import annotations

import runpy
import sys
from pathlib import Path

import numpy as np
import pytest

EXAMPLE = Path(__file__).parent.parent / "examples" / "compose_controller.py"


def test_the_example_is_short_and_reads_no_scenario_file() -> None:
    text = EXAMPLE.read_text(encoding="utf-8")
    assert len(text.splitlines()) < 60
    assert "load_scenario" not in text and "run_scenario" not in text and ".yaml" not in text


def test_the_composed_controller_lifts_a_box_of_unknown_mass(monkeypatch: pytest.MonkeyPatch,
                                                             capsys: pytest.CaptureFixture[str]) -> None:
    monkeypatch.setattr(sys, "argv", [str(EXAMPLE), "15"])
    run = runpy.run_path(str(EXAMPLE), run_name="__main__")
    out, plate = run["out"], run["plate"]
    assert run["mass"] == 15.0
    assert out["mass_estimate"][-1] == pytest.approx(15.0, rel=0.05)  # eq. 5 from the base F/T alone
    assert out["object_pos"][-1, 2] - out["object_pos"][0, 2] > 0.3  # the box went up with the palms
    assert np.nanmax(np.abs(out["zmp_contact"][:, 0])) < plate.radius  # the floor's CoP stayed on the plate
    assert "15 kg box" in capsys.readouterr().out
