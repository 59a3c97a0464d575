"""Sensor fault injection and what the safety layer makes of it, in closed loop.

The fault-injection matrix (:mod:`heavylift.studies.fault_matrix`: 6 fault kinds x 4 phases of the
pick-up, plus the balance and slip cases) runs once per session on two processes; the
10-minute hold is marked ``slow`` (see the README's "Safety and faults" section).
"""

import dataclasses
import hashlib
import json
import math

import numpy as np
import pytest

from heavylift.cli.main import main
from heavylift.scenario.load import load_scenario
from heavylift.exceptions import ConfigError
from heavylift.studies.fault_matrix import FAULTS, WINDOWS, aggregate, markdown, run_matrix
from heavylift.core.safety.faults import Fault, FaultInjector, FaultSpec, resolve_faults
from heavylift.analysis.metrics import summarize
from heavylift.core.safety import SafetySettings
from heavylift.sim.factories import robot_of
from heavylift.sim.runner import run_scenario

from kist19_names import JOINT_NAMES


@pytest.mark.parametrize("faults, message", [
    ("[{sensor: ft, kind: drift, start: 1}]", "faults[0].kind must be one of dropout, stuck, nan, bias"),
    ("[{sensor: imu, kind: nan, start: 1}]", "faults[0].sensor must be one of ft, encoder"),
    ("[{sensor: ft, kind: nan}]", "faults[0].start is required"),
    ("[{sensor: ft, kind: nan, start: [3, 1]}]", "faults[0].start: the window must satisfy 0 <= lo <= hi"),
    ("[{sensor: ft, kind: nan, start: -1}]", "faults[0].start: must be >= 0"),
    ("[{sensor: ft, kind: bias, start: 1}]", "faults[0].value is required for kind bias"),
    ("[{sensor: ft, kind: bias, start: 1, value: .nan}]", "faults[0].value: must be a finite number"),
    ("[{sensor: ft, kind: dropout, start: 1, channel: fz}]",
     "faults[0].channel: kind dropout acts on the whole sensor"),
    ("[{sensor: ft, kind: nan, start: 1, joint: 3}]", "faults[0].joint is for sensor encoder"),
    ("[{sensor: encoder, kind: nan, start: 1}]", "faults[0].joint is required"),
    ("[{sensor: encoder, kind: nan, start: 1, joint: left_knee}]",
     "faults[0].joint must be a joint of the robot 'kist19'"),
    ("[{sensor: encoder, kind: offset, start: 1, joint: 2, value: 0.1, when: 2}]", "unknown key 'faults[0].when'"),
    ("[{sensor: ft, kind: nan, start: 1, duration: 0}]", "faults[0].duration: must be > 0"),
    ("{sensor: ft}", "faults: must be a list"),
    ("[3]", "faults[0] must be a mapping"),
])
def test_bad_fault_specs_are_one_line_errors_naming_the_key(faults, message):
    with pytest.raises(ConfigError) as err:
        load_scenario("pickup", [f"faults={faults}"])
    assert message in str(err.value) and "\n" not in str(err.value)


def test_fault_draws_are_seeded_inside_their_window_and_apart_from_the_noise():
    spec = [FaultSpec.from_dict({"sensor": "ft", "kind": "nan", "start": [2.0, 3.0]}),
            FaultSpec.from_dict({"sensor": "encoder", "kind": "nan", "start": 1.5, "joint": "random"})]
    a, b, c = (resolve_faults(spec, seed, JOINT_NAMES) for seed in (4, 4, 5))
    assert a == b and a != c
    assert all(2.0 <= resolve_faults(spec, s, JOINT_NAMES)[0].start <= 3.0 for s in range(20))
    assert len({resolve_faults(spec, s, JOINT_NAMES)[1].channel for s in range(40)}) > 10  # joints spread over the 19


STILL = "name: still\nsensor: {ft_noise_std: 2.0}\nestimator: {tare_s: 0.1}\ntasks:\n  - {phase: settle, hold: 0.3}\n"


def test_faults_drawn_at_random_leave_the_sensor_noise_as_it_was(tmp_path):
    """The F/T noise [N, N·m] has its own generator: adding faults whose time and joint are drawn
    changes no sample of it before the first fault, and another seed changes every sample."""
    path = tmp_path / "still.yaml"
    path.write_text(STILL)
    faults = "faults=[{sensor: encoder, kind: offset, value: 0.05, joint: random, start: [0.2, 0.25]}]"
    plain, faulty = (run_scenario(load_scenario(path, extra)) for extra in ([], [faults]))
    other = run_scenario(load_scenario(path, ["seed=1"]))
    before = plain.log.arrays()["t"] < 0.2  # the window's start: no fault before it
    ft_plain, ft_faulty, ft_other = (r.log.arrays()["ft"][before] for r in (plain, faulty, other))
    assert np.array_equal(ft_plain, ft_faulty)
    assert not np.array_equal(plain.log.arrays()["q"], faulty.log.arrays()["q"])  # the fault did act
    assert np.std(np.diff(ft_plain[:, 2])) > 1.0  # the noise is there (2 N std per sample)
    assert not np.isclose(ft_plain, ft_other).all(axis=1).any()


def test_the_injector_delivers_what_each_fault_kind_means():
    reading = np.arange(6.0)
    inj = FaultInjector([Fault("ft", "dropout", 1.0, 0.01)])
    assert inj.wrench(0.999, reading) == (pytest.approx(reading), True)
    value, fresh = inj.wrench(1.0, reading + 1)
    assert not fresh and np.array_equal(value, reading)  # the last delivered sample, again
    assert inj.wrench(1.02, reading + 2)[1]
    inj = FaultInjector([Fault("ft", "stuck", 1.0)])
    inj.wrench(0.5, reading)
    assert all(np.array_equal(inj.wrench(t, reading + t)[0], reading) and inj.wrench(t, reading)[1]
               for t in (1.0, 2.0, 3.0))
    inj = FaultInjector([Fault("ft", "bias", 1.0, value=50.0, channel=2)])
    assert inj.wrench(1.5, reading)[0][2] == 52.0 and inj.wrench(0.5, reading)[0][2] == 2.0
    inj = FaultInjector([Fault("ft", "nan", 1.0, channel=-1), Fault("encoder", "offset", 2.0, value=0.1, channel=4)])
    assert np.isnan(inj.wrench(1.0, reading)[0]).all()
    q, qdot = inj.encoders(2.0, np.zeros(19), np.ones(19))
    assert q[4] == 0.1 and np.count_nonzero(q) == 1 and qdot.sum() == 19


SHORT = ("name: short\nsensor: {ft_noise_std: 2.0}\ntasks:\n"
         "  - {phase: settle, hold: 1.0}\n"
         "  - {phase: approach, frame: object, left: [0, 0.2, 0], right: [0, -0.2, 0], move: 1.5}\n")


def test_with_no_fault_the_safety_layer_changes_nothing(tmp_path):
    """The monitor is a pass-through while all is well: the same log as without it, bit for bit."""
    path = tmp_path / "short.yaml"
    path.write_text(SHORT)
    on, off = (run_scenario(load_scenario(path, [f"safety.enabled={e}"])).log.arrays() for e in ("true", "false"))
    for name in ("q", "qdot", "tau", "ft", "com", "mass_estimate", "palm_target"):
        assert np.array_equal(on[name], off[name], equal_nan=True), name
    assert not on["fault_count"].any() and not on["safety_mode"].any()


def test_same_config_and_seed_give_a_bit_identical_log_with_faults_on(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(SHORT + "faults:\n  - {sensor: ft, kind: bias, value: 60, start: [1.2, 1.8]}\n"
                            "  - {sensor: encoder, kind: offset, value: 0.05, joint: random, start: [1.9, 2.0]}\n")
    digests, summaries = [], []
    for seed in (3, 3, 4):
        out = tmp_path / f"run{len(digests)}"
        assert main(["run", str(path), "--out", str(out), "--quiet", "--no-plots", "--seed", str(seed)]) == 1
        digests.append(hashlib.sha256((out / "log.npz").read_bytes()).hexdigest())
        summaries.append(json.loads((out / "summary.json").read_text()))
    assert digests[0] == digests[1] and digests[0] != digests[2]
    assert summaries[0]["faults"] == summaries[1]["faults"]
    assert summaries[0]["faults"][0]["kind"] == "ft_step" and summaries[0]["success"] is False
    assert summaries[0]["reason"].startswith("ft_step (ft)")


def test_the_balance_guard_stops_the_reach_that_tips_a_robot_without_com_task():
    """Planner none tips the plate while reaching (tests/test_pickup.py); the guard refuses first."""
    s = summarize(run_scenario(load_scenario("pickup", ["planner.kind=none"])))
    assert not s["tipped"] and s["max_plate_tilt_deg"] < 1.0 and s["aborted"] and not s["success"]
    # the static prediction refuses the plan, or the measured ZMP (heavylift.core.safety.zmp_watch) stops it first
    assert [f["kind"] for f in s["faults"]] == ["balance"]
    assert "refused" in s["reason"] or "measured ZMP" in s["reason"]


@pytest.fixture(scope="module")
def matrix():
    return run_matrix(seed=0, workers=2)


def test_the_matrix_covers_every_fault_in_every_phase(matrix):
    injected = [r for r in matrix if math.isfinite(r.injected_at)]
    assert len(injected) == len(FAULTS) * len(WINDOWS)
    assert {(r.window, r.fault) for r in injected} == {(w[0], f[0]) for w in WINDOWS for f in FAULTS}
    for r in injected:
        window = next(w for w in WINDOWS if w[0] == r.window)[2]
        assert window[0] <= r.injected_at <= window[1]


def test_every_injected_fault_is_detected_as_its_kind_within_the_stated_time(matrix):
    bounds_ms = {"ft_dropout": 6, "ft_stuck": 51, "ft_nan": 1, "ft_step": 11, "encoder_nan": 1, "encoder_jump": 1}
    # while grasping or lifting an F_z step is watched for the load window (heavylift.core.safety): a load
    # arriving through the palms moves the palm springs, a bias does not
    settings = SafetySettings()
    load_ms = settings.ft_step_ticks + 1e3 * settings.ft_step_load_window_s + 1
    for r in matrix:
        if math.isfinite(r.injected_at):
            assert r.detected and r.detected_as[0] == r.expected, (r.window, r.fault, r.detected_as)
            lifting = r.window in ("pickup: taking the weight", "pickup_quick: quick lift")
            bound = load_ms if r.expected == "ft_step" and lifting else bounds_ms[r.expected]
            assert 0 <= r.detection_s <= bound * 1e-3, (r.window, r.fault, r.detection_s)
            assert r.false_faults == 0 and not r.success and r.reason.startswith(r.expected)


def test_no_run_of_the_matrix_tips_the_plate_or_drops_the_object(matrix):
    agg = aggregate(matrix)
    assert agg["tips"] == 0 and agg["drops_over_5cm"] == 0
    assert all(r.max_tilt_deg < 1.0 for r in matrix)
    assert all(r.object_drop_m <= 0.05 for r in matrix)


def test_a_fault_while_holding_keeps_the_box_and_the_last_good_mass_estimate(matrix):
    for r in matrix:
        if r.window == "pickup: holding 20 kg":
            assert r.held_at_end, r.fault
            assert abs(r.mass_estimate_kg - 20.0) < 0.5, (r.fault, r.mass_estimate_kg)  # not 28 kg for the bias


def test_infeasible_lifts_and_a_slipping_grasp_end_in_a_careful_abort(matrix):
    cases = {r.fault: r for r in matrix if not math.isfinite(r.injected_at)}
    assert len(cases) == 3
    for r in cases.values():
        assert r.detected and r.detected_as == [r.expected], (r.fault, r.detected_as)
        assert not r.success and not r.tipped and not r.dropped and not r.held_at_end  # set down and released
    assert "refused" in cases["plate radius 0.125 m, u_x 0.25 m"].reason
    assert cases["plate radius 0.125 m, u_x 0.25 m"].detection_s <= 1.5  # at the end of the tare, before reaching
    assert "lift aborted" in cases["60 kg box at x 0.6 m"].reason
    assert next(r for name, r in cases.items() if "weak" in name).reason.startswith("slip")


def test_the_matrix_table_reports_every_run(matrix):
    text = markdown(matrix)
    assert text.count("\n| ") >= len(matrix) + 3 and "**missed**" not in text


@pytest.mark.slow
def test_a_ten_minute_hold_of_the_20kg_box_keeps_its_mass_estimate_and_raises_no_fault():
    """600 s of hold after the Table 1 lift: about 3.5 min of CPU, so left out of the default run
    (``uv run pytest -m slow`` runs it; ``benchmarks/long_hold.py`` prints its numbers)."""
    config = load_scenario("pickup")
    config = config.with_changes(tasks=[*config.tasks[:-1], dataclasses.replace(config.tasks[-1], hold=600.0)])
    result = run_scenario(config)
    summary = summarize(result)
    log = result.log.arrays()
    t, m = log["t"], log["mass_estimate"].astype(float)
    hold = t >= t[-1] - 600.0 + 1.0  # from 1 s into the hold, when the lift's transient has passed
    assert summary["faults"] == [] and summary["success"] and summary["held_at_end"]
    assert np.max(np.abs(m[hold] - m[hold][0])) < 0.2  # no drift beyond 0.2 kg over the 10 minutes
    assert abs(m[-1] - 20.0) < 0.2


@pytest.mark.parametrize("scenario, own, foreign", [
    ("pickup_g1", "left_elbow_joint", "left_elbow"),
    ("pickup_talos", "arm_left_4_joint", "waist_pitch"),
])
def test_encoder_faults_name_the_run_robots_own_joints_and_refuse_another_robots(
        scenario: str, own: str, foreign: str, capsys: pytest.CaptureFixture[str]) -> None:
    config = load_scenario(scenario, [f"faults=[{{sensor: encoder, kind: nan, start: 1.5, joint: {own}}}]"])
    names = robot_of(config).joint_names
    (fault,) = resolve_faults(list(config.faults), config.seed, names)
    assert fault.joint == own and names[fault.channel] == own and own in fault.describe()
    # kist19's name is no joint of this robot: one line naming the field, exit 2, nothing run
    args = ["run", scenario, "--set", f"faults=[{{sensor: encoder, kind: nan, start: 1.5, joint: {foreign}}}]",
            "--out", "/nonexistent/never-written"]
    assert main(args) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "faults[0].joint" in err[0] and f"'{foreign}'" in err[0]
    assert f"of the robot '{config.robot.spec}'" in err[0] and f"0-{len(names) - 1}" in err[0]
