"""Parquet twins of results tables: the column types read off the CSV text, atomic writes."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from heavylift.io.outputs import write_via
from heavylift.io.results_table import column_type, read_rows, to_arrow, write_parquet


@pytest.mark.parametrize("cells, kind", [
    (["True", "False", ""], "bool"),
    (["1", "-20", ""], "int64"),
    (["1", "2.5"], "float64"),  # an integer-looking cell in a float column stays a number
    (["nan", "0.1", "inf"], "float64"),
    (["1_000"], "string"),  # Python's int() would take it; a CSV reader would not
    (["[0.1, 0.2]", "1.0"], "string"),
    (["bpb", "bp"], "string"),
    (["", ""], "string"),
    (["99999999999999999999"], "float64"),  # past int64
])
def test_a_column_is_the_narrowest_type_its_cells_fit(cells, kind):
    assert column_type(cells) == kind


def test_the_point_id_stays_text_even_when_it_reads_as_a_number(tmp_path: Path):
    rows = [{"point_id": "12e45", "x": "0.5", "ok": "True"}, {"point_id": "0042", "x": "", "ok": "False"}]
    table = to_arrow(["point_id", "x", "ok"], rows)
    assert table.column("point_id").to_pylist() == ["12e45", "0042"]
    assert table.column("x").to_pylist() == [0.5, None]
    path = write_parquet(tmp_path / "results.csv", ["point_id", "x", "ok"], rows)
    assert path.name == "results.parquet"
    assert read_rows(path) == [{"point_id": "12e45", "x": "0.5", "ok": "True"},
                               {"point_id": "0042", "x": "", "ok": "False"}]


def test_floats_read_back_as_the_csv_wrote_them(tmp_path: Path):
    cells = [repr(1 / 3), repr(-0.0), "nan", repr(1e-300)]
    rows = [{"v": c} for c in cells]
    back = [r["v"] for r in read_rows(write_parquet(tmp_path / "t.csv", ["v"], rows))]
    assert back[:2] + back[3:] == cells[:2] + cells[3:] and math.isnan(float(back[2]))


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path: Path):
    path = tmp_path / "results.parquet"
    path.write_bytes(b"old")

    def broken(tmp: str) -> None:
        Path(tmp).write_bytes(b"half")
        raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        write_via(path, broken)
    assert path.read_bytes() == b"old"
    assert [p.name for p in tmp_path.iterdir()] == ["results.parquet"]
