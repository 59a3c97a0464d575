"""The planner figures (paper Figs. 2 and 8) are written whole, and only they are written."""

from __future__ import annotations

from pathlib import Path

from heavylift.reports.planner_plots import write_planner_figures

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def test_writes_both_figures_and_no_temporaries(tmp_path: Path) -> None:
    out_dir = tmp_path / "figures" / "nested"  # does not exist yet
    paths = write_planner_figures(out_dir)
    assert [p.name for p in paths] == ["fig2_planners.png", "fig8_reference.png"]
    for path in paths:
        assert path.parent == out_dir
        data = path.read_bytes()
        assert len(data) > 10_000  # a drawn figure, not an empty canvas
        assert data.startswith(PNG_SIGNATURE)
        assert data.rstrip(b"\x00").endswith(b"IEND\xaeB`\x82")  # the PNG is complete
    assert sorted(p.name for p in out_dir.iterdir()) == ["fig2_planners.png", "fig8_reference.png", "heavylift.json"]


def test_rewriting_replaces_the_files(tmp_path: Path) -> None:
    first = [p.read_bytes() for p in write_planner_figures(tmp_path)]
    second = [p.read_bytes() for p in write_planner_figures(tmp_path)]
    assert [len(b) for b in first] == [len(b) for b in second]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["fig2_planners.png", "fig8_reference.png", "heavylift.json"]
