"""The Table 1 pick-up end to end: the paper's Fig. 7 figures, and the planners that fail it.

These are closed-loop simulations (about 5 s of wall time each); each is run once per session.
"""

import hashlib
import json
from functools import cache
from pathlib import Path

import numpy as np
import pytest

from heavylift.cli.main import main
from heavylift.scenario.load import load_scenario
from heavylift.analysis.metrics import summarize
from heavylift.io.runlog import load_log
from heavylift.sim.runner import run_scenario
from heavylift.studies.runs import default_run_dir


@cache
def _summary(scenario: str, *overrides: str) -> dict:
    return summarize(run_scenario(load_scenario(scenario, list(overrides))))


@pytest.fixture(scope="module")
def default_run(tmp_path_factory):
    """`heavylift run pickup` through the CLI, as a user runs it."""
    out = tmp_path_factory.mktemp("runs") / "pickup"
    code = main(["run", "pickup", "--out", str(out), "--quiet"])
    return code, out, json.loads((out / "summary.json").read_text()), load_log(out / "log.npz")


def test_the_summary_carries_the_controller_comparison_numbers_of_its_own_log(default_run):
    """issue 18: Στ² over the run and the hold, the reaching errors and the controller tick are in
    every run's summary.json, and agree with the logged channels they come from."""
    _, _, summary, log = default_run
    tau2 = (log["tau"].astype(float) ** 2).sum(axis=1)
    assert summary["tau2_mean_run_Nm2"] == pytest.approx(tau2.mean(), rel=1e-12)
    phases = list(log["phases"])
    hold = log["phase"] == phases.index("hold")
    assert summary["tau2_mean_hold_Nm2"] == pytest.approx(tau2[hold].mean(), rel=1e-12)
    reach = log["phase"] == phases.index("approach")
    err = np.linalg.norm(log["palm"][reach].astype(float) - log["palm_target"][reach].astype(float), axis=2)
    assert summary["reach_palm_err_rms_m"] == pytest.approx(np.sqrt(np.mean(err**2)), rel=1e-12)
    assert 0.0 < summary["reach_palm_err_rms_m"] < 0.05  # the palms reach their targets to centimetres
    tick = summary["controller_tick_us"]
    assert 0.0 < tick["median"] <= tick["p99"]


def test_cli_run_writes_a_complete_run_folder(default_run):
    code, out, summary, log = default_run
    assert code == 0
    for name in ("log.npz", "config.yaml", "summary.json", "scene.xml",
                 "fig7_palms.png", "fig7_zmp_com.png", "fig8_com_vs_xobj.png"):
        assert (out / name).is_file(), name
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no staging left behind
    required = {"scenario", "planner", "success", "tipped", "max_plate_tilt_deg", "support_radius_m",
                "zmp_x_peak_m", "zmp_margin_min_m", "mass_true_kg", "mass_estimate_kg", "object_lift_m",
                "object_slip_m", "com_x_final_m", "sim_time_s", "wall_time_s", "real_time_factor"}
    assert required <= set(summary)
    assert len(log["t"]) == round(summary["sim_time_s"] / 0.001) + 1


def test_bpb_lifts_the_20kg_box_as_in_fig7(default_run):
    _, _, s, log = default_run
    assert s["success"] and not s["tipped"]
    assert s["max_plate_tilt_deg"] < 1.0
    assert 0 < s["zmp_margin_min_m"] and s["zmp_x_peak_m"] < 0.25  # paper: peak ~0.24 of 0.25
    assert abs(s["mass_estimate_kg"] - 20.0) < 0.02 * 20.0
    assert s["object_slip_m"] < 0.01
    assert s["com_x_final_m"] == pytest.approx(-0.075, abs=0.015)  # Fig. 7 settles near -0.075
    assert log["com"][:, 0].max() == pytest.approx(0.15, abs=0.03)  # reaching: ~0.15
    # held at the Table 1 lift target for the last 3 s, box still between the palms
    t = log["t"]
    last = t >= t[-1] - 3.0
    target = log["palm_target"][last]
    assert np.allclose(target[:, 0], [0.20, -0.20, 0.60]) and np.allclose(target[:, 1], [0.20, 0.20, 0.60])
    box = log["object_pos"][last]
    assert np.all(np.abs(box[:, 0] - 0.20) < 0.03) and np.all(np.abs(box[:, 2] - 0.60) < 0.03)


def test_measured_zmp_agrees_with_the_floor_contacts(default_run):
    """The F/T ZMP is the robot's, the contact CoP adds the plate's weight at the centre."""
    _, _, s, log = default_run
    m_plate, g = 10.0, 9.81
    fz = log["ft"][:, 2].astype(float)
    predicted = log["zmp_ft"][:, 0] * fz / (fz + m_plate * g)
    settled = log["t"] > 1.0
    assert np.nanmax(np.abs(predicted[settled] - log["zmp_contact"][settled, 0])) < 0.01


def test_the_default_pickup_raises_no_fault(default_run):
    """The safety layer (heavylift.core.safety) stays silent on the Table 1 lift: no fault, no abort."""
    _, _, s, log = default_run
    assert s["faults"] == [] and s["reason"] is None and not s["aborted"]
    assert not log["fault_count"].any() and not log["safety_mode"].any()
    assert s["object_drop_m"] == 0.0 and s["guard_margin_min_m"] > 0.05


#: The planner alone, as the paper compares them: without the balance guard of heavylift.core.safety,
#: which refuses or aborts these lifts before the plate tips (tests/test_safety.py).
NO_GUARD = "safety.balance.enabled=false"


def test_without_a_com_task_the_robot_tips():
    s = _summary("pickup", "planner.kind=none", NO_GUARD)
    assert s["tipped"] and not s["success"]


def test_a_box_the_fixed_planner_cannot_balance_bpb_lifts():
    """x_t = 0 without mass compensation carries 20 kg (see README) but tips with 40 kg.

    The planners' balance alone, so "can I lift it?" (heavylift.core.safety.lift_check) is off in
    both: with its μ of 0.5 (the user's lower bound, not the pads') it sets the 40 kg box back down
    on grip for either planner (390 N of squeeze needed a palm, 300 N pressed)."""
    no_check = "safety.lift_check.enabled=false"
    fixed = _summary("pickup", "planner.kind=fixed", "object.mass=40", NO_GUARD, no_check)
    bpb = _summary("pickup", "object.mass=40", no_check)
    assert fixed["tipped"] and not fixed["success"]
    assert bpb["success"] and not bpb["tipped"]


def test_smoothing_keeps_a_quick_lift_on_the_plate():
    """Eq. 6: when the estimate steps (quick lift), tau = 0 tips the plate, the default does not.

    The physics of eq. 6 alone, without the safety layer (whose balance guard would stop the
    tau = 0 lift as its measured ZMP reached the plate's edge)."""
    off = "safety.enabled=false"
    sharp, smooth = _summary("pickup_quick", "planner.tau=0", off), _summary("pickup_quick", off)
    assert smooth["success"] and smooth["max_plate_tilt_deg"] < 1.0
    assert sharp["tipped"] and sharp["max_plate_tilt_deg"] > 2 * smooth["max_plate_tilt_deg"]


def test_the_quick_lift_keeps_a_centimetre_of_zmp_margin_with_the_safety_layer_on():
    """pickup_quick as shipped: the weight steps on (the feed-forward loop through the support) before
    the CoM moves, so the F/T ZMP peaks where the unmoved CoM and the load put it; the box's mass and
    the planner's margin keep that peak a centimetre inside the edge, and the guard never aborts."""
    s = _summary("pickup_quick")
    assert s["success"] and not s["tipped"] and not s.get("aborted")
    assert s["zmp_margin_min_m"] >= 0.01


@pytest.mark.parametrize("override", ["sensor.ft_noise_std=2", "robot.mass_error_kg=1"])
def test_still_succeeds_with_sensor_noise_and_a_model_off_by_1kg(override):
    s = _summary("pickup", override)
    assert s["success"] and s["max_plate_tilt_deg"] < 1.0
    assert abs(s["mass_estimate_kg"] - 20.0) < 0.02 * 20.0


def _short(tmp_path, name="short.yaml"):
    path = tmp_path / name
    path.write_text("name: short\nsensor: {ft_noise_std: 2.0}\nestimator: {tare_s: 0.5}\ntasks:\n"
                    "  - {phase: settle, hold: 0.6}\n"
                    "  - {phase: approach, frame: object, left: [0, 0.2, 0], right: [0, -0.2, 0], move: 1.5}\n")
    return path


def test_same_config_and_seed_give_a_bit_identical_log(tmp_path):
    digests = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        assert main(["run", str(_short(tmp_path)), "--out", str(out), "--quiet", "--no-plots", "--seed", "3",
                     "--set", "object.present=false"]) == 0
        digests.append(hashlib.sha256((out / "log.npz").read_bytes()).hexdigest())
    assert digests[0] == digests[1]
    other = tmp_path / "other"
    main(["run", str(_short(tmp_path)), "--out", str(other), "--quiet", "--no-plots", "--seed", "4",
          "--set", "object.present=false"])
    assert hashlib.sha256((other / "log.npz").read_bytes()).hexdigest() != digests[0]  # the noise differs


def test_a_qp_run_gets_its_own_default_folder_and_the_jt_name_stays():
    jt = load_scenario("pickup", [])
    qp = load_scenario("pickup", ["controller.kind=qp"])
    assert str(default_run_dir(jt)) == str(Path("runs") / "pickup-bpb-seed0")  # the name the docs use
    assert str(default_run_dir(qp)) == str(Path("runs") / "pickup-bpb-qp-seed0")
    qp = load_scenario("pickup", ["controller.kind=qp"], planner="bp", seed=4)
    assert default_run_dir(qp).name == "pickup-bp-qp-seed4"


def test_run_says_when_it_replaces_an_earlier_run_and_names_the_controller(tmp_path, capsys):
    out = tmp_path / "run"
    args = ["run", str(_short(tmp_path)), "--out", str(out), "--quiet", "--no-plots", "--set", "object.present=false"]
    assert main(args) == 0
    first = capsys.readouterr()
    assert "replacing" not in first.err and "controller" not in first.out  # the jt line as before
    assert main([*args, "--set", "controller.kind=qp"]) == 0
    second = capsys.readouterr()
    assert second.err.count("replacing the earlier run in") == 1 and str(out) in second.err
    assert "controller qp" in second.out.splitlines()[0]


def test_the_controller_cannot_see_the_object_mass(tmp_path):
    """Until the palms touch the box, the torques do not depend on its true mass."""
    logs = [run_scenario(load_scenario(_short(tmp_path), [f"object.mass={m}", "sensor.ft_noise_std=0"])).log.arrays()
            for m in (5.0, 30.0)]
    assert np.array_equal(logs[0]["tau"], logs[1]["tau"])
