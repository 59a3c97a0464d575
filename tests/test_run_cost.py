"""The fixed cost of one run (heavylift.studies.run_cost): every stage measured, in a fresh worker.

Speed is not asserted (benchmarks report, tests do not time): only that the report is complete
and consistent with itself.
"""

import math

import yaml

from heavylift.studies.run_cost import fixed_costs

from bad_inputs import TINY


def test_the_fixed_cost_report_has_every_stage_and_adds_up(tmp_path):
    path = tmp_path / "tiny.yaml"
    path.write_text(yaml.safe_dump(TINY))
    c = fixed_costs(str(path))
    stages = ("import_s", "load_scenario_s", "scene_compile_ms", "model_copy_ms", "setup_s", "loop_s", "summary_s",
              "folder_no_plots_s", "folder_plots_s")
    for key in stages:
        assert math.isfinite(c[key]) and c[key] >= 0.0, key
    assert c["loop_s"] > 0.0
    assert math.isclose(c["sweep_fixed_per_run_s"], c["load_scenario_s"] + c["setup_s"] + c["summary_s"])
    assert 0.0 < c["sweep_fixed_share"] < 1.0 and 0.0 < c["plots_share_of_a_run_folder"] < 1.0
