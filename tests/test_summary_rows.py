"""The summary rows shared by ``heavylift run``'s printout and ``report.html`` (reports.summary_rows)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from heavylift.reports.html import report_html
from heavylift.reports.summary_rows import REPORT_ONLY_ROWS, ROWS_BY_KIND, row_labels, summary_table


def test_the_report_labels_are_the_cli_labels_first():
    labels = row_labels()
    seen: set[str] = set()
    for rows in ROWS_BY_KIND.values():
        for key, label, _ in rows:
            if isinstance(key, str) and key not in seen:  # the first kind that has the key words it
                assert labels[key][0] == label, key
                seen.add(key)
    cli_keys = {k for rows in ROWS_BY_KIND.values() for k, _, _ in rows if isinstance(k, str)}
    assert not cli_keys & {k for k, _, _ in REPORT_ONLY_ROWS}  # one wording per key
    assert all(re.search(r"\[[^\]]+\]$", label) for key, (label, _) in labels.items() if key.endswith("_m"))


def test_summary_table_skips_missing_keys_and_says_n_a_for_nan():
    text = summary_table({"success": True, "max_plate_tilt_deg": math.nan, "zmp_x_peak_m": 0.2271})
    lines = text.splitlines()
    assert len(lines) == 3
    assert lines[1].split()[-1] == "n/a" and lines[2].split()[-1] == "0.227"


def test_the_page_shows_labelled_keys_by_label_and_unknown_keys_raw(tmp_path: Path):
    summary = {"scenario": "s", "planner": "bpb", "seed": 0, "success": True, "guard_plan_lag_s": 0.04,
               "zmp_margin_min_raw_m": 0.023, "some_new_key": 1.5}
    (tmp_path / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    heads = re.findall(r'<th scope="row">([^<]*)</th>', report_html(tmp_path, "final-name"))
    labels = row_labels()
    assert heads[:3] == [labels[k][0] for k in ("success", "guard_plan_lag_s", "zmp_margin_min_raw_m")]
    assert heads[3] == "some_new_key"
    assert "final-name" in report_html(tmp_path, "final-name")


def test_on_feet_the_rows_name_the_soles_and_on_a_plate_the_plate():
    summary = {"success": True, "tipped": False, "max_plate_tilt_deg": 0.1, "rim_lift_max_mm": 0.07,
               "rocked": False, "support_radius_m": 0.091}
    plate = summary_table({**summary, "support": "plate"})
    feet = summary_table({**summary, "support": "feet"})
    assert plate == summary_table(summary)  # a plate, or a summary without the key: the plate's words
    assert "plate radius [m]" in plate and "plate tipped" in plate and "sole" not in plate
    assert "plate" not in feet and "sole lift off the floor, largest [mm]" in feet
    assert "support front edge" in feet
    # the numbers are the same, row by row: only the labels change
    assert [line.split()[-1] for line in plate.splitlines()] == [line.split()[-1] for line in feet.splitlines()]



def test_the_page_words_the_feet_rows_as_the_cli(tmp_path: Path):
    summary = {"scenario": "s", "planner": "bpb", "seed": 0, "support": "feet", "success": True,
               "rim_lift_max_mm": 0.07, "support_radius_m": 0.091}
    (tmp_path / "summary.json").write_text(json.dumps(summary), encoding="utf-8")
    heads = re.findall(r'<th scope="row">([^<]*)</th>', report_html(tmp_path, "r"))
    assert "sole lift off the floor, largest [mm]" in heads and "plate radius [m]" not in heads
