"""The load chart: its bisection, its pick-up, and the physics at the paper's Table 1 point."""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from heavylift.studies.chart import (CHART_BOX, DEFAULT_X, DEFAULT_Z, TIPPED, ChartCell, box_fits, chart_cells,
                                     chart_jobs, chart_tasks, largest_mass, probe_overrides)
from heavylift.scenario.load import load_scenario
from heavylift.exceptions import ConfigError
from heavylift.reports.chart_plots import ChartTable, write_chart_figures
from heavylift.studies.sweep import run_config


def threshold_lift(limit: float, calls: list[float]):
    def lift(mass: float) -> dict:
        calls.append(mass)
        ok = mass <= limit
        return {"success": ok, "tipped": not ok, "stopped_early": False, "held_at_end": True,
                "zmp_margin_min_m": 0.1 - mass / 1000}
    return lift


@settings(max_examples=300, deadline=None)
@given(limit=st.floats(0.0, 80.0), resolution=st.sampled_from([0.25, 0.5, 1.0, 2.0]))
def test_bisection_brackets_the_limit_within_the_resolution(limit, resolution):
    calls: list[float] = []
    result = largest_mass(threshold_lift(limit, calls), mass_max=64.0, resolution=resolution)
    if limit < resolution:
        assert result.mass_max_kg == 0.0 and result.runs == 1 and result.limited_by == TIPPED
    elif limit >= 64.0 - resolution:
        assert result.mass_max_kg == 64.0 - resolution and math.isnan(result.mass_fail_kg)
    else:
        assert result.mass_max_kg <= limit < result.mass_fail_kg
        assert result.mass_fail_kg - result.mass_max_kg <= resolution
        assert result.limited_by == TIPPED
    assert result.runs == len(calls) <= 1 + math.ceil(math.log2(64.0 / resolution))
    assert len(set(calls)) == len(calls)  # no mass is probed twice
    if result.mass_max_kg > 0:
        assert result.zmp_margin_at_max_m == pytest.approx(0.1 - result.mass_max_kg / 1000)


def test_chart_pickup_at_the_table1_height_is_table1():
    """At z = 0.20 m the chart's task sequence is the shipped pick-up's, but for a shorter final hold."""
    shipped = load_scenario("pickup").tasks
    ours = chart_tasks(0.20)
    assert ours[:-1] == [task.to_dict() for task in shipped[:-1]]
    assert ours[-1]["phase"] == shipped[-1].phase == "hold" and ours[-1]["hold"] < shipped[-1].hold
    # higher boxes still go up at the end
    assert chart_tasks(0.60)[-2]["left"][2] == pytest.approx(0.70)


def test_a_box_that_would_overlap_the_plate_is_left_out():
    assert box_fits(ChartCell("bpb", 0.25, 0.30, 0.2))  # near face at 0.25: just clear of a 0.25 m plate
    assert not box_fits(ChartCell("bpb", 0.30, 0.30, 0.2))
    assert not box_fits(ChartCell("bpb", 0.25, 0.30, 0.2), box=(0.20, 0.30, 0.20))  # the Table 1 box


def test_every_cell_of_the_default_chart_is_a_valid_scenario():
    cells = chart_cells(DEFAULT_X, DEFAULT_Z)
    jobs = chart_jobs(cells)
    n = len(DEFAULT_X) * len(DEFAULT_Z) * 3
    assert len(jobs) == n and len({j.id for j in jobs}) == n
    assert min(DEFAULT_X) == 0.30 and max(DEFAULT_X) == 0.80 and min(DEFAULT_Z) == 0.10 and max(DEFAULT_Z) == 0.60
    with pytest.raises(ConfigError, match=r"object\.z"):
        chart_jobs(chart_cells([0.6], [0.05]))  # the box would sink into the floor
    with pytest.raises(ConfigError, match=r"planner\.kind"):
        chart_jobs(cells[:1], base={"planner.kind": "bp"})  # the chart sets it itself


def _probe(cell: ChartCell, mass: float) -> dict:
    return run_config(load_scenario("pickup", probe_overrides(cell, mass)))[0]


def test_at_the_table1_point_bpb_lifts_20kg_and_no_com_task_tips():
    """The chart's own pick-up reproduces Table 1 with BPB, and without a CoM task it tips."""
    bpb = _probe(ChartCell("bpb", 0.25, 0.60, 0.20), 20.0)
    assert bpb["success"] and not bpb["tipped"] and bpb["object_lift_m"] > 0.3
    none = _probe(ChartCell("none", 0.25, 0.60, 0.20), 20.0)
    assert none["tipped"] and not none["success"]


def test_figures_are_written_from_a_table(tmp_path):
    rows = []
    for planner, scale in (("bpb", 1.0), ("bp", 0.8), ("none", 0.0)):
        for z in (0.10, 0.35, 0.60):
            for x in (0.30, 0.55, 0.80):
                mass = scale * 40 * (0.9 - x)
                rows.append({"planner": planner, "plate.radius": "0.25", "object.x": str(x), "object.z": str(z),
                             "mass_max_kg": str(mass), "limited_by": "tipped" if mass < 20 else "dropped"})
    rows[0]["mass_max_kg"], rows[0]["limited_by"] = "nan", "n/a"
    table = ChartTable(rows)
    assert table.mass.shape == (3, 1, 3, 3) and math.isnan(table.mass[0, 0, 0, 0])
    assert table.mass[1, 0, 2, 1] == pytest.approx(0.8 * 40 * (0.9 - 0.55))
    paths = write_chart_figures(tmp_path, rows)
    assert [p.name for p in paths] == ["load_chart_heatmap.png", "load_chart_curves.png"]
    assert all(p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for p in paths)
    assert CHART_BOX[1] == 0.30  # the Table 1 squeeze needs the 0.30 m width


def test_a_chart_per_controller_keeps_eq8_cells_as_they_were_and_runs_the_qp_in_its_own():
    jt_only = chart_jobs(chart_cells([0.6], [0.2], ["bpb"]))
    both = chart_jobs(chart_cells([0.6], [0.2], ["bpb"], controllers=("jt", "qp")))
    assert len(both) == 2 and both[0].id == jt_only[0].id  # eq. 8's cells resume into old chart folders
    assert both[1].id != both[0].id and both[1].columns["controller"] == "qp" and "controller" not in both[0].columns
    assert both[0].payload.scenario_config.controller.kind == "jt"
    assert both[1].payload.scenario_config.controller.kind == "qp"
    with pytest.raises(ConfigError, match=r"controller\.kind.*--controllers"):
        chart_jobs(chart_cells([0.6], [0.2], ["bpb"]), base={"controller.kind": "qp"})
    rows = [{"planner": "bpb", "controller": c, "plate.radius": "0.25", "object.x": "0.6", "object.z": "0.2",
             "mass_max_kg": m, "limited_by": "tipped"} for c, m in (("", "20.5"), ("qp", "18.0"))]
    table = ChartTable(rows)  # an eq. 8 row written before the column existed has it empty
    assert table.planners == ["bpb", "bpb+qp"] and table.mass[:, 0, 0, 0].tolist() == [20.5, 18.0]


# ------------------------------------------------------------------ another robot (issue 16)
def test_a_robot_is_charted_from_its_own_pickup():
    from heavylift.studies.chart import robot_pickup, shifted_tasks

    pickup = robot_pickup("g1")
    own = load_scenario("pickup_g1")
    assert pickup.scenario == "pickup_g1" and pickup.box == tuple(own.object.size)
    assert 30.0 < pickup.robot_mass < 40.0  # G1 29-DOF: 33.3 kg from its URDF's inertials
    # a box 0.10 m lower: the world-frame targets go down with it, the object-frame ones are relative
    low = shifted_tasks(pickup.tasks, -0.10)
    for before, after in zip(pickup.tasks, low):
        for side in ("left", "right"):
            target = before.target(side)
            if target is None:
                continue
            shift = 0.0 if before.frame == "object" else -0.10
            assert after[side][:2] == list(target[:2])
            assert after[side][2] == pytest.approx(target[2] + shift)
    cell = ChartCell("bpb", pickup.radius, pickup.x, pickup.z - 0.10)
    (job,) = chart_jobs([cell], robot="g1", mass_max=8.0, resolution=1.0)
    config = job.payload.scenario_config
    assert config.robot.spec == "g1" and config.object.z == pytest.approx(pickup.z - 0.10)
    assert job.payload.robot_mass == pytest.approx(pickup.robot_mass)


def test_chart_figures_carry_the_payload_ratio(tmp_path):
    rows = [{"planner": "bpb", "plate.radius": "0.2", "object.x": "0.3", "object.z": z, "mass_max_kg": "4.0",
             "limited_by": "tipped", "payload_ratio": str(4.0 / 33.3)} for z in ("0.75", "0.85")]
    paths = write_chart_figures(tmp_path, rows, robot_mass=33.3, table1=False)
    assert all(p.stat().st_size > 10_000 for p in paths)
    # a robot on its feet, a torque-bound cell: drawn too
    rows[0]["limited_by"] = "torque"
    (tmp_path / "feet").mkdir()
    feet = write_chart_figures(tmp_path / "feet", rows, robot_mass=90.3, table1=False, support="feet")
    assert all(p.stat().st_size > 10_000 for p in feet)


def test_a_box_the_arms_cannot_hold_is_charted_as_torque_bound_with_its_reason():
    from heavylift.studies.chart import TORQUE, failure_mode

    def lift(mass: float) -> dict:
        ok = mass <= 2.5
        return {"success": ok, "tipped": False, "rocked": False, "held_at_end": ok, "zmp_margin_min_m": 0.15,
                "torque_limit_ticks_pct": 0.1 if ok else 12.0,
                "reason": None if ok else "the object fell 0.80 m"}

    result = largest_mass(lift, mass_max=8.0, resolution=0.5)
    assert result.mass_max_kg == 2.5 and result.mass_fail_kg == 3.0
    assert result.limited_by == TORQUE
    assert result.reason == "the object fell 0.80 m; torque at a limit 12.0 % of ticks; least ZMP margin 0.150 m"
    # below the 1 % share a drop is a drop, and a tip is a tip whatever the torque
    assert failure_mode({"held_at_end": False, "torque_limit_ticks_pct": 0.5}) == "dropped"
    assert failure_mode({"tipped": True, "torque_limit_ticks_pct": 50.0}) == TIPPED
    # nothing failed up to mass_max: no reason
    assert largest_mass(lambda m: lift(0.0), mass_max=4.0, resolution=1.0).reason == ""


def test_every_reason_a_chart_cell_can_fail_for_has_a_letter_on_the_heatmap():
    from heavylift.reports.chart_plots import LIMIT_MARKS
    from heavylift.studies.chart import DROPPED, NOT_LIFTED, ROCKED, TORQUE

    reasons = {TIPPED, ROCKED, DROPPED, NOT_LIFTED, TORQUE}
    assert reasons == set(LIMIT_MARKS)
    assert len(set(LIMIT_MARKS.values())) == len(reasons)  # one letter each, none shared


def test_heatmap_labels_of_the_default_uneven_x_grid_do_not_overlap():
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    from heavylift.reports.chart_plots import _heatmap

    rows = [{"planner": "bpb", "plate.radius": "0.25", "object.x": str(x), "object.z": str(z),
             "mass_max_kg": str(58.0 - 70 * (x - 0.3)), "limited_by": "rocked"}
            for x in DEFAULT_X for z in DEFAULT_Z]
    fig = _heatmap(ChartTable(rows))
    FigureCanvasAgg(fig).draw()
    ax = fig.axes[0]
    boxes = [t.get_window_extent() for t in ax.texts if t.get_text().endswith(" R")]
    assert len(boxes) == len(DEFAULT_X) * len(DEFAULT_Z)
    assert not any(a.overlaps(b) for k, a in enumerate(boxes) for b in boxes[k + 1:])
    # each label sits inside its own cell: its centre maps back to the cell's index
    centres = sorted({round(float(ax.transData.inverted().transform(((b.x0 + b.x1) / 2, b.y0))[0]))
                      for b in boxes})
    assert centres == list(range(len(DEFAULT_X)))


def test_two_cells_at_one_place_are_refused_before_the_chart_folder_is_made(tmp_path):
    from heavylift.studies.chart import load_chart

    cells = chart_cells([0.3, 0.3], [0.6], ["bpb"])  # the same place twice: one point id
    with pytest.raises(ConfigError, match="same place"):
        load_chart(cells, tmp_path / "chart", progress=False)
    assert not (tmp_path / "chart").exists()


def test_on_its_feet_the_box_needs_to_clear_only_the_soles_not_a_plate():
    from heavylift.sim.factories import support_of

    region = support_of(load_scenario("pickup_talos"))
    assert region.kind == "feet"
    cell = ChartCell("bpb", 0.25, 0.29, 0.9)  # TALOS's pick-up x 0.33 less 4 cm; the radius is unused
    assert not box_fits(cell)  # against a 0.25 m plate its near face (0.24 m) would not clear
    assert box_fits(cell, front_x=region.front_edge_x)  # the soles end at x 0.09 m
    assert not box_fits(ChartCell("bpb", 0.25, region.front_edge_x + 0.04, 0.9), front_x=region.front_edge_x)


def test_chart_of_a_robots_own_scenario_gives_the_largest_mass_its_run_lifts(tmp_path):
    """``chart --robot FILE --scenario S`` probes S itself (its box and tasks, not the default
    robot's nor the suggested ones) and its largest mass is what ``run S --robot FILE`` lifts."""
    import yaml

    from own_robot import write_robot
    from heavylift.robots import build_robot, load_robot_spec
    from heavylift.scenario.suggest import suggest_pickup
    from heavylift.studies.chart import chart_cell, robot_pickup

    own = write_robot(tmp_path)
    section = suggest_pickup(build_robot(load_robot_spec(own))).section
    holds = {"settle": 1.0, "approach": 0.5, "grasp": 1.0, "lift": 0.5, "hold": 1.5}
    tasks = [{**t, **({"hold": holds[t["phase"]]} if "hold" in t else {}),
              **({"move": 2.0} if "move" in t else {})} for t in section["tasks"]]
    short = tmp_path / "short.yaml"
    short.write_text(yaml.safe_dump({"name": "short_own", "seed": 0, "safety": {"enabled": False},
                                     **{k: v for k, v in section.items() if k != "tasks"}, "tasks": tasks}))
    pickup = robot_pickup(str(own), str(short))
    assert (pickup.scenario, pickup.x, pickup.z) == (str(short), section["object"]["x"], section["object"]["z"])
    cell = ChartCell("bpb", pickup.radius, pickup.x, pickup.z)
    (job,) = chart_jobs([cell], robot=str(own), robot_scenario=str(short), mass_max=8.0, resolution=2.0)
    assert job.payload.scenario_config.tasks == load_scenario(str(short)).tasks  # S's own tasks
    row, _ = chart_cell(job.payload)

    def lifts(mass: float) -> bool:
        summary = run_config(load_scenario(str(short), [f"robot.spec={own}", f"object.mass={mass}"]))[0]
        return bool(summary["success"]) and not summary.get("rocked")

    best, failed = row["mass_max_kg"], row["mass_fail_kg"]
    assert best >= 2.0 and lifts(best)
    assert math.isnan(failed) or (failed - best <= 2.0 and not lifts(failed))
