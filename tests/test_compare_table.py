"""``heavylift compare``'s printed table (:func:`heavylift.cli.commands.compare.format_table`):
the rows issue 18 asks of a jt/qp comparison that a run's summary carries, built from
hand-made summaries (no run)."""

from __future__ import annotations

from heavylift.cli.commands.compare import format_table


def _summary(controller: str, margin: float, solve: dict[str, float] | None) -> dict:
    return {"success": True, "zmp_x_peak_m": 0.25 - margin, "zmp_margin_min_m": margin,
            "controller": controller, "qp_solve_failures": None if solve is None else 3, "qp_solve_us": solve}


def _row(table: str, title: str) -> list[str]:
    line = next(line for line in table.splitlines() if line.strip().startswith(title))
    return line[len("  ") + 18:].split()


def test_the_least_zmp_margin_and_the_qp_solve_time_are_rows_per_controller():
    summaries = {"jt": _summary("jt", 0.0204, None),
                 "qp": _summary("qp", 0.0104, {"median": 40.3, "p99": 1223.6})}
    table = format_table(summaries, ["jt", "qp"])
    assert _row(table, "ZMP margin min [m]") == ["0.0204", "0.0104"]
    assert _row(table, "QP solve [µs]") == ["n/a", "40/1224"]  # median/p99; eq. 8 solves nothing
    assert _row(table, "QP failures") == ["n/a", "3"]


def test_a_run_without_the_qp_has_no_solve_row():
    table = format_table({"bpb": _summary("jt", 0.02, None), "bp": _summary("jt", 0.01, None)}, ["bpb", "bp"])
    assert "QP solve" not in table and "QP failures" not in table
    assert _row(table, "ZMP margin min [m]") == ["0.0200", "0.0100"]
