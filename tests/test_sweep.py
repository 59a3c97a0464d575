"""Sweeps: spec validation before any run, identical tables on processes and Ray, kill and resume.

The mechanics run on a tiny scenario (0.8 s of simulated reach, well under a second a point) so
that whole sweeps are cheap; the points differ in planner, box position and noise seed, so a
row filed under the wrong point would show.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from heavylift.cli.main import main
from heavylift.exceptions import ConfigError
from heavylift.io.results_table import parquet_path
from heavylift.studies.append_table import Job, RESULTS_FILE, TIMINGS_FILE, read_table
from heavylift.studies.executor import ProcessBackend, RayBackend, prepare_out_dir, run_jobs
from heavylift.scenario.load import load_scenario
from heavylift.studies.sweep import run_config, run_sweep
from heavylift.studies.sweep_spec import SweepError, load_sweep, point_id, yaml_text

from bad_inputs import TINY  # the tiny scenario the probe and the output tests use too


def run_point(overrides: dict[str, Any], scenario: str = "pickup") -> dict[str, Any]:
    """The summary of one run of ``scenario`` with ``overrides`` (dotted key → value)."""
    return run_config(load_scenario(scenario, overrides))[0]


def table_metadata(path: str | Path) -> dict[str, str]:
    """The schema metadata of a Parquet table (versions, spec), decoded."""
    import pyarrow.parquet as pq

    raw = pq.read_schema(path).metadata or {}
    return {k.decode(): v.decode() for k, v in raw.items() if not k.startswith(b"ARROW:")}


SPEC = {
    "scenario": "tiny.yaml",
    "base": {"sensor.ft_noise_std": 2.0},
    "grid": {"planner.kind": ["bpb", "bp"], "object.x": [0.5, 0.6], "seed": [0, 1]},
}


def write_spec(folder: Path, spec: dict, name: str = "spec.yaml") -> Path:
    (folder / "tiny.yaml").write_text(yaml.safe_dump(TINY), encoding="utf-8")
    path = folder / name
    path.write_text(yaml.safe_dump(spec, sort_keys=False), encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def spec_path(tmp_path_factory) -> Path:
    return write_spec(tmp_path_factory.mktemp("spec"), SPEC)


@pytest.fixture(scope="module")
def reference(spec_path, tmp_path_factory) -> Path:
    """The sweep on two local worker processes, uninterrupted."""
    out = tmp_path_factory.mktemp("ref") / "sweep"
    run_sweep(load_sweep(spec_path), out, ProcessBackend(2), progress=False)
    return out / RESULTS_FILE


# ----------------------------------------------------------------------- validation, before any run


@pytest.mark.parametrize("spec, named", [
    ({"scenario": "pickup", "grid": {"object.mas": [10]}}, "object.mas"),
    ({"scenario": "pickup", "grid": {"object.mass": []}}, "grid.object.mass"),
    ({"scenario": "pickup", "grid": {"object.mass": [10, -5]}}, "object.mass"),
    ({"scenario": "pickup", "random": {"n": 3, "ranges": {"object.mass": [-5, 30]}}}, "object.mass"),
    ({"scenario": "pickup", "random": {"n": 3, "ranges": {"object.mass": []}}}, "random.ranges.object.mass"),
    ({"scenario": "pickup", "random": {"n": 3, "ranges": {"object.mass": [30, 5]}}}, "random.ranges.object.mass"),
    ({"scenario": "pickup", "random": {"n": 0, "ranges": {"object.mass": [5, 30]}}}, "random.n"),
    ({"scenario": "pickup", "random": {"n": 3, "sed": 1, "ranges": {"object.mass": [5, 30]}}}, "random.sed"),
    ({"scenario": "pickup", "grid": {"planner.kind": ["bpb", "bbp"]}}, "planner.kind"),
    ({"scenario": "pickup", "base": {"plate.radiu": 0.2}, "grid": {"seed": [0]}}, "plate.radiu"),
    ({"scenario": "pickup", "grdi": {"seed": [0]}}, "grdi"),
    ({"scenario": "pickup", "grid": {"seed": [0]}, "random": {"n": 1, "ranges": {"seed": [0, 3]}}}, "grid: or random:"),
    ({"scenario": "pickup", "base": {"seed": 1}, "grid": {"seed": [0]}}, "seed"),
    ({"scenario": "nosuch", "grid": {"seed": [0]}}, "scenario"),
    # each value is fine alone, the combination is not: the box would sink into the floor
    ({"scenario": "pickup", "grid": {"object.z": [0.15, 0.3], "object.size": [[0.2, 0.3, 0.36]]}}, "point 0"),
])
def test_a_bad_spec_fails_before_any_run_naming_the_key(tmp_path, monkeypatch, capsys, spec, named):
    import heavylift.studies.sweep as sweep_module

    def no_runs(*_):
        raise AssertionError("a run started")

    monkeypatch.setattr(sweep_module, "run_config", no_runs)
    path = write_spec(tmp_path, spec)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--out", str(out), "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and named in err and str(path) in err, err
    assert not out.exists()


def test_random_draws_are_reproducible_and_inside_their_ranges(tmp_path):
    spec = {"scenario": "pickup", "random": {"n": 40, "seed": 3, "ranges": {
        "object.mass": [5, 30], "seed": [0, 1000], "planner.kind": ["bpb", "bp"]}}}
    a = load_sweep(write_spec(tmp_path, spec, "a.yaml"))
    b = load_sweep(write_spec(tmp_path, spec, "b.yaml"))
    assert [p.id for p in a.points] == [p.id for p in b.points]
    masses = [p.config.object.mass for p in a.points]
    assert all(5 <= m <= 30 for m in masses) and len(set(masses)) == 40
    assert {p.config.planner.kind for p in a.points} == {"bpb", "bp"}
    assert all(isinstance(p.config.seed, int) for p in a.points)


def test_grid_is_the_product_with_base_applied(spec_path):
    sweep = load_sweep(spec_path)
    assert len(sweep.points) == 8
    assert {(p.config.planner.kind, p.config.object.x, p.config.seed) for p in sweep.points} == {
        (k, x, s) for k in ("bpb", "bp") for x in (0.5, 0.6) for s in (0, 1)}
    assert all(p.config.sensor.ft_noise_std == 2.0 for p in sweep.points)


@settings(max_examples=200, deadline=None)
@given(st.one_of(st.floats(allow_nan=False), st.integers(-10**9, 10**9), st.booleans(), st.text(max_size=12),
                 st.lists(st.floats(allow_nan=False, allow_infinity=False), max_size=4)))
def test_override_values_read_back_as_written(value):
    assert yaml.safe_load(yaml_text(value)) == value


def test_point_ids_ignore_key_order_but_not_values():
    assert point_id({"a": 1.0, "b": "x"}) == point_id({"b": "x", "a": 1.0})
    assert point_id({"a": 1.0}) != point_id({"a": 1.0000001})


# ----------------------------------------------------------------------- running


def test_the_table_has_every_point_once_in_spec_order(spec_path, reference):
    rows = read_table(reference)
    sweep = load_sweep(spec_path)
    assert [r["point_id"] for r in rows] == [p.id for p in sweep.points]
    assert [int(r["index"]) for r in rows] == list(range(8))
    for row, point in zip(rows, sweep.points):
        assert row["planner.kind"] == point.config.planner.kind == row["planner"]
        assert float(row["object.x"]) == point.config.object.x
        assert int(row["seed"]) == point.config.seed
    assert not {"wall_time_s", "real_time_factor"} & set(rows[0])  # machine-dependent: in timings.csv
    assert len(read_table(reference.parent / TIMINGS_FILE)) == 8
    # the points differ physically: planner, reach and noise seed all show in the numbers
    assert len({r["torque_sq_mean"] for r in rows}) == 8
    by_seed = {}
    for r in rows:  # the noise seed alone changes the measured ZMP
        by_seed.setdefault((r["planner.kind"], r["object.x"]), set()).add(r["zmp_x_peak_m"])
    assert all(len(peaks) == 2 for peaks in by_seed.values())


def test_the_parquet_table_holds_the_csv_rows_typed_with_versions_and_spec(spec_path, reference):
    import mujoco
    import pyarrow as pa
    import pyarrow.parquet as pq

    import heavylift

    csv_rows = read_table(reference)
    table = pq.read_table(reference.parent / "results.parquet")
    assert table.column_names == list(csv_rows[0])
    assert table.num_rows == len(csv_rows) == 8
    types = dict(zip(table.column_names, table.schema.types))
    assert types["point_id"] == pa.string() and types["planner"] == pa.string()
    assert types["index"] == pa.int64() and types["seed"] == pa.int64()
    assert types["success"] == pa.bool_() and types["torque_sq_mean"] == pa.float64()
    for i, row in enumerate(csv_rows):  # every cell: the same value, as its type reads the CSV text
        for name, cell in row.items():
            value = table.column(name)[i].as_py()
            if cell == "":
                assert value is None, name
            elif types[name] == pa.float64():
                assert value == float(cell) or (math.isnan(value) and cell == "nan"), name
            elif types[name] == pa.int64():
                assert value == int(cell), name
            elif types[name] == pa.bool_():
                assert value is (cell == "True"), name
            else:
                assert value == cell, name
    meta = table_metadata(reference.parent / "results.parquet")
    assert meta["heavylift.version"] == heavylift.__version__ and meta["mujoco.version"] == mujoco.__version__
    assert meta["heavylift.spec"] == spec_path.read_text(encoding="utf-8")
    assert json.loads(meta["heavylift.sweep"])["points"] == 8
    # read back through heavylift's reader, the Parquet file gives the CSV's rows
    assert read_table(reference.parent / "results.parquet") == csv_rows


def _square(x):
    return {"square": float(x * x), "big": bool(x > 1)}, {}


def test_chart_and_tune_tables_resume_from_the_parquet_twin_alone(tmp_path):
    """chart and tune go through run_jobs: with only NAME.parquet left, a resume reads it and runs nothing."""
    jobs = [Job(point_id({"x": i}), {"x": i}, i) for i in range(3)]  # ids as a resume accepts them
    prepare_out_dir(tmp_path, {"what": "squares"}, resume=False, results_file="chart.csv")
    first = run_jobs(jobs, _square, tmp_path, ProcessBackend(1), progress=False, results_file="chart.csv")
    (tmp_path / "chart.csv").unlink()

    def no_run(x):
        raise AssertionError("a finished job ran again")

    class Inline:
        def map_unordered(self, work, items):
            for i, item in enumerate(items):
                yield i, work(item)

        def close(self):
            pass

    again = run_jobs(jobs, no_run, tmp_path, Inline(), resume=True, progress=False, results_file="chart.csv")
    assert [float(r["square"]) for r in again] == [0.0, 1.0, 4.0] == [float(r["square"]) for r in first]
    assert [r["big"] for r in again] == ["False", "False", "True"]
    assert read_table(tmp_path / "chart.csv") == read_table(tmp_path / "chart.parquet")


def test_a_worker_gives_what_an_in_process_run_gives(spec_path, reference):
    row = read_table(reference)[5]
    summary = run_point({"sensor.ft_noise_std": 2.0, "planner.kind": row["planner.kind"],
                         "object.x": float(row["object.x"]), "seed": int(row["seed"])},
                        str(spec_path.parent / "tiny.yaml"))
    assert summary["torque_sq_mean"] == float(row["torque_sq_mean"])
    assert summary["zmp_margin_min_m"] == float(row["zmp_margin_min_m"])


def test_ray_cluster_gives_the_identical_table(spec_path, reference, tmp_path):
    from heavylift.studies.executor import RayStartError, import_ray, start_local_ray

    ray = import_ray()  # the optional extra heavylift[ray], also in the dev group: plain `uv run pytest` has it
    try:  # retried; only a node that never came up (the machine, not heavylift) skips the test
        start_local_ray(num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level="ERROR",
                        _node_ip_address="127.0.0.1")  # the test's cluster stays on loopback
    except RayStartError as err:
        pytest.skip(str(err))
    try:
        backend = RayBackend()
        run_sweep(load_sweep(spec_path), tmp_path / "ray", backend, progress=False)
    finally:
        ray.shutdown()
    assert (tmp_path / "ray" / RESULTS_FILE).read_bytes() == reference.read_bytes()
    assert (tmp_path / "ray" / "results.parquet").read_bytes() == parquet_path(reference).read_bytes()


def test_a_killed_sweep_resumed_has_every_point_exactly_once(spec_path, reference, tmp_path):
    out = tmp_path / "killed"
    table = out / RESULTS_FILE
    proc = subprocess.Popen([sys.executable, "-m", "heavylift.cli.main", "sweep", str(spec_path), "--out", str(out),
                             "--workers", "1", "--quiet"], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    rows = 0
    # No race between reading the table and the kill: the sweep's whole process group is frozen
    # (SIGSTOP) while the table is read, and killed while still frozen, so the rows read are the
    # rows the kill leaves; it runs on (SIGCONT) only while fewer than 3 are done.
    while time.monotonic() < deadline and proc.poll() is None:
        os.killpg(proc.pid, signal.SIGSTOP)
        rows = max(0, table.read_text().count("\n") - 1) if table.exists() else 0  # complete rows
        if rows >= 3:
            break
        os.killpg(proc.pid, signal.SIGCONT)
        time.sleep(0.02)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the driver and its worker, frozen mid-run, no clean-up
    proc.wait()
    done_before = read_table(table)
    assert 3 <= rows <= len(done_before) < 8

    with pytest.raises(SweepError, match="--resume"):
        run_sweep(load_sweep(spec_path), out, ProcessBackend(2), progress=False)
    rows_after = run_sweep(load_sweep(spec_path), out, ProcessBackend(2), resume=True, progress=False)
    ids = [r["point_id"] for r in rows_after]
    assert len(ids) == len(set(ids)) == 8
    # the finished points were kept, not redone: their timing rows are the first session's
    timings = {r["point_id"]: r for r in read_table(out / TIMINGS_FILE)}
    assert len(timings) == 8
    first_session = {r["point_id"] for r in done_before}
    stamp = max(float(timings[i]["finished_unix_s"]) for i in first_session)
    assert all(float(timings[i]["finished_unix_s"]) > stamp for i in set(ids) - first_session)
    assert table.read_bytes() == reference.read_bytes()
    assert parquet_path(table).read_bytes() == parquet_path(reference).read_bytes()


def test_a_row_torn_by_a_kill_is_run_again(spec_path, reference, tmp_path):
    out = tmp_path / "torn"
    out.mkdir()
    text = reference.read_text()
    lines = text.splitlines(keepends=True)
    (out / RESULTS_FILE).write_text("".join(lines[:4]) + lines[4][: len(lines[4]) // 2])  # 3 rows, 1 torn
    (out / "sweep.json").write_text((reference.parent / "sweep.json").read_text())
    rows = run_sweep(load_sweep(spec_path), out, ProcessBackend(2), resume=True, progress=False)
    assert len(rows) == 8
    assert (out / RESULTS_FILE).read_bytes() == reference.read_bytes()


def test_resume_refuses_a_folder_of_another_sweep(spec_path, reference, tmp_path):
    import shutil

    folder = shutil.copytree(reference.parent, tmp_path / "copy")
    other = dict(SPEC, base={"sensor.ft_noise_std": 1.0})
    path = write_spec(spec_path.parent, other, "other.yaml")
    with pytest.raises(SweepError, match="different sweep"):
        run_sweep(load_sweep(path), folder, ProcessBackend(1), resume=True, progress=False)
    assert (folder / RESULTS_FILE).read_bytes() == reference.read_bytes()


def test_cli_sweep_prints_the_table_path(spec_path, tmp_path, capsys):
    spec = {"scenario": "tiny.yaml", "grid": {"planner.tau": [0.2, 0.8]}}
    path = write_spec(tmp_path, spec)
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "2", "--quiet"]) == 0
    assert str(tmp_path / "o" / RESULTS_FILE) in capsys.readouterr().out
    rows = read_table(tmp_path / "o" / RESULTS_FILE)
    assert [float(r["planner.tau"]) for r in rows] == [0.2, 0.8]
    assert all(math.isfinite(float(r["torque_sq_mean"])) for r in rows)


def test_ray_missing_is_one_clear_line(monkeypatch, tmp_path, capsys):
    import builtins

    real_import = builtins.__import__

    def no_ray(name, *args, **kwargs):
        if name == "ray" or name.startswith("ray."):
            raise ImportError("No module named 'ray'")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_ray)
    path = write_spec(tmp_path, {"scenario": "tiny.yaml", "grid": {"seed": [0]}})
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--ray", "auto", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "heavylift[ray]" in err and len(err.strip().splitlines()) == 1


def test_bad_override_in_a_point_names_the_point(tmp_path):
    with pytest.raises(ConfigError, match=r"object\.z"):
        load_sweep(write_spec(tmp_path, {"scenario": "pickup", "grid": {"object.z": [0.05]}}))


def test_a_run_that_raises_stops_the_sweep_with_one_line_naming_the_point(tmp_path, capsys):
    # a task list that closes a gripper the shipped robot does not have: the loader's checks pass
    # (grip is a valid command), the run itself raises when it builds the plant
    path = write_spec(tmp_path, {"scenario": "tiny.yaml", "grid": {"planner.tau": [0.5]}})
    gripping = dict(TINY, tasks=[*TINY["tasks"], {"phase": "grasp", "hold": 0.1, "grip": "close"}])
    (tmp_path / "tiny.yaml").write_text(yaml.safe_dump(gripping), encoding="utf-8")
    assert main(["sweep", str(path), "--out", str(tmp_path / "o"), "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "planner.tau=0.5" in err and "--resume" in err, err
    assert "gripper" in err, err


# ----------------------------------------------------------------------- corrupted rows (issue 13 class 9)


def _corrupt(table: Path, kind: str) -> list[str]:
    """Spoil rows 2 and 5 of ``table`` in the way ``kind`` names; returns their point ids."""
    import csv
    import io

    rows = list(csv.reader(io.StringIO(table.read_text(encoding="utf-8"))))
    header = rows[0]
    ids = [rows[2][0], rows[5][0]]
    for r in (rows[2], rows[5]):
        if kind == "unparsable":
            r[header.index("torque_sq_mean")] = "12x!"
        elif kind == "not-its-id":
            r[header.index("object.x")] = "0.55"
        elif kind == "bad-id":
            r[0] = "zz" + r[0][2:]
        elif kind == "not-utf8":
            r[header.index("success")] = "\udcff"
    buffer = io.StringIO()
    csv.writer(buffer, lineterminator="\n").writerows(rows)
    table.write_bytes(buffer.getvalue().encode("utf-8", "surrogateescape"))
    return ids


@pytest.mark.parametrize("kind", ["unparsable", "not-its-id", "bad-id", "not-utf8"])
def test_resume_reruns_corrupted_rows_and_says_how_many(kind, spec_path, reference, tmp_path, capsys):
    import shutil

    out = shutil.copytree(reference.parent, tmp_path / "c")
    ids = _corrupt(out / RESULTS_FILE, kind)
    assert main(["sweep", str(spec_path), "--out", str(out), "--resume", "--workers", "1", "--quiet"]) == 0
    err = capsys.readouterr().err
    assert "2 corrupted rows of results.csv will run again" in err, err
    if kind != "not-utf8":  # an undecodable line is named by its number
        assert ids[0][2:] in err  # the message names the bad point
    assert (out / RESULTS_FILE).read_bytes() == reference.read_bytes()


def test_resume_of_a_table_whose_header_is_not_utf8_is_one_line(spec_path, reference, tmp_path, capsys):
    import shutil

    out = shutil.copytree(reference.parent, tmp_path / "h")
    (out / RESULTS_FILE).write_bytes(b"\xff\xfe" + reference.read_bytes())
    assert main(["sweep", str(spec_path), "--out", str(out), "--resume", "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not UTF-8" in err[0] and "Traceback" not in err[0]


@pytest.mark.parametrize("spoil, named", [
    (lambda h: "this is not a header at all, just junk text", "its first column is 'this is not a header"),
    (lambda h: h.replace("object.x", "object\0x"), "the column name 'object\\x00x' is not one heavylift writes"),
    (lambda h: h.replace("point_id", "pont_id"), "its first column is 'pont_id', not point_id"),
    (lambda h: h + ",lorem ipsum", "the column name 'lorem ipsum' is not one heavylift writes"),
    (lambda h: h.replace("object.x", "success"), "the column success appears twice"),
    (lambda h: h.replace("object.x", "object_x"), "it lacks the column object.x of this work's points"),
], ids=["junk", "nul", "renamed-id", "junk-column", "twice", "lacks"])
def test_resume_refuses_a_corrupted_header_and_leaves_the_table(spoil, named, spec_path, reference, tmp_path,
                                                                capsys):
    """Issue 25 class 5: a resumed header is what heavylift wrote, or the resume is refused (was: kept, and its
    junk columns added to the rebuilt tables)."""
    import shutil

    out = shutil.copytree(reference.parent, tmp_path / "h")
    header, _, body = reference.read_text(encoding="utf-8").partition("\n")
    spoiled = spoil(header) + "\n" + body
    (out / RESULTS_FILE).write_text(spoiled, encoding="utf-8")
    assert main(["sweep", str(spec_path), "--out", str(out), "--resume", "--workers", "1", "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "the header is corrupted" in err[0] and named in err[0], err
    assert (out / RESULTS_FILE).read_text(encoding="utf-8") == spoiled  # nothing rewritten


def test_the_default_sweep_folder_is_under_runs_not_beside_the_spec():
    from heavylift.cli.commands.sweep import default_sweep_dir

    out = default_sweep_dir(Path("sweeps") / "robustness.yaml")
    assert out == Path("runs") / "sweep-robustness"
    assert "sweeps" not in out.parts  # not inside the tracked folder of the spec


def _sleepy(x):
    import time as _time

    _time.sleep(0.2 if x else 0.0)
    return x


def test_stopping_the_pool_after_a_worker_died_leaves_no_worker_and_no_traceback(capfd):
    """A worker killed just before the stop is the case in which Pool.terminate() alone respawns one
    behind its own back (a BrokenPipeError traceback on the terminal, under load): the stop ends
    every worker, respawns none, and the error still reaches the caller."""
    import multiprocessing
    import os
    import signal as _signal

    backend = ProcessBackend(2)
    results = backend.map_unordered(_sleepy, list(range(12)))
    first = next(results)
    assert first[0] == first[1]
    workers = multiprocessing.active_children()
    assert len(workers) >= 2
    os.kill(workers[0].pid, _signal.SIGKILL)
    with pytest.raises(KeyboardInterrupt):
        results.throw(KeyboardInterrupt())
    assert multiprocessing.active_children() == []
    assert "Traceback" not in capfd.readouterr().err


class _FlakyRay:
    """A stand-in for ``ray`` whose ``init`` raises the given errors in turn, then succeeds."""

    def __init__(self, errors):
        self.errors, self.inits, self.shutdowns = list(errors), 0, 0

    def init(self, **kwargs):
        self.inits += 1
        if self.errors:
            raise self.errors.pop(0)

    def shutdown(self):
        self.shutdowns += 1


def test_a_ray_node_that_fails_to_start_is_tried_again(monkeypatch):
    import heavylift.studies.executor as executor

    timed_out = Exception("The current node timed out during startup. This could happen because ...")
    fake = _FlakyRay([timed_out, ConnectionError("GCS refused")])
    monkeypatch.setattr(executor, "import_ray", lambda: fake)
    executor.start_local_ray(attempts=3, pause_s=0.0, num_cpus=1)
    assert (fake.inits, fake.shutdowns) == (3, 2)  # each failed node shut down before the next try


def test_a_ray_node_that_never_starts_is_one_line_and_a_wrong_argument_is_not_retried(monkeypatch):
    import heavylift.studies.executor as executor

    fake = _FlakyRay([RuntimeError("raylet died\nCheck failed: node_manager.cc:3576")] * 5)
    monkeypatch.setattr(executor, "import_ray", lambda: fake)
    with pytest.raises(executor.RayStartError) as caught:
        executor.start_local_ray(attempts=2, pause_s=0.0)
    assert fake.inits == 2 and "\n" not in str(caught.value)
    assert "after 2 tries" in str(caught.value) and "RuntimeError: raylet died" in str(caught.value)
    fake = _FlakyRay([TypeError("init() got an unexpected keyword argument 'num_cpu'")])
    monkeypatch.setattr(executor, "import_ray", lambda: fake)
    with pytest.raises(TypeError):
        executor.start_local_ray(attempts=3, pause_s=0.0, num_cpu=1)
    assert fake.inits == 1
