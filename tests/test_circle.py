"""The circle test of the paper's Sec. 4.2 (Figs. 4 and 5): tracking, CoM ranges, consumed torque.

Two closed-loop runs in all (``heavylift compare circle``: BPB and BP, 28 s simulated each, two
worker processes), made once for this module; everything else is arithmetic on small inputs.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from heavylift.cli.main import main
from heavylift.scenario.load import load_scenario
from heavylift.core.control.whole_body import orientation_error
from heavylift.exceptions import ConfigError, ParameterError
from heavylift.analysis.metrics import FAR_X_M, NEAR_X_M, circle_metrics, circle_windows
from heavylift.core.model import RobotModel
from kist19_names import JOINT_NAMES
from heavylift.core.planning.com_planners import BpbPlanner
from heavylift.io.runlog import load_log
from heavylift.core.planning.sequencer import FINGERS_FORWARD, Segment, TaskSequencer, minimum_jerk_integral

START = {"left": np.array([0.3, 0.2, 0.45]), "right": np.array([0.3, -0.2, 0.45])}
CIRCLE_KEYS = {"tau2_mean_Nm2", "tau2_near_Nm2", "tau2_far_Nm2", "track_err_rms_m", "com_err_rms_m"}


# --------------------------------------------------------------------------- the smooth start


def test_circle_ramp_starts_and_stops_at_rest_and_keeps_the_turns_whole():
    seg = Segment("circle", circle=(0.5, 0.6, 0.5, 6.0, 3.0, 0.2), ramp=3.0)
    seq = TaskSequencer([seg], START)
    assert seq.duration == pytest.approx(3.0 + 18.0 + 3.0)
    w, r = 2 * math.pi / 6.0, 0.25
    speeds = {t: np.linalg.norm(seq.sample(t)[2]["left"]) for t in (0.0, 1.5, 3.0, 10.0, 21.0, 22.5, 24.0)}
    assert speeds[0.0] == pytest.approx(0.0, abs=1e-12) and speeds[24.0] == pytest.approx(0.0, abs=1e-12)
    assert speeds[1.5] == pytest.approx(0.5 * w * r) and speeds[22.5] == pytest.approx(0.5 * w * r)
    for t in (3.0, 10.0, 21.0):
        assert speeds[t] == pytest.approx(w * r)
    # a ramp covers half the angle full speed would in that time; the turns in between are whole
    assert minimum_jerk_integral(1.0) == pytest.approx(0.5)
    top = seq.sample(3.0)[1]["left"].copy()
    assert np.allclose(top, (0.5, 0.2, 0.85))  # a quarter turn from the near point, over the top
    assert np.allclose(seq.sample(21.0)[1]["left"], top)
    pts = np.array([seq.sample(t)[1]["right"].copy() for t in np.linspace(0, 24, 241)])
    assert np.allclose(np.hypot(pts[:, 0] - 0.5, pts[:, 2] - 0.6), r) and np.allclose(pts[:, 1], -0.2)


def test_circle_ramp_velocity_is_the_derivative_of_position():
    seq = TaskSequencer([Segment("circle", circle=(0.5, 0.6, 0.5, 6.0, 1.0, 0.2), ramp=2.0)], START)
    h = 1e-6
    for t in (0.4, 1.999, 2.001, 5.0, 7.9, 9.5):
        v = seq.sample(t)[2]["left"].copy()
        ahead, behind = seq.sample(t + h)[1]["left"].copy(), seq.sample(t - h)[1]["left"].copy()
        assert np.allclose(v, (ahead - behind) / (2 * h), atol=1e-6)


def test_negative_ramp_is_rejected(tmp_path):
    with pytest.raises(ParameterError, match="ramp"):
        Segment("circle", circle=(0.5, 0.6, 0.5, 6.0, 1.0, 0.2), ramp=-1.0)
    with pytest.raises(ConfigError, match=r"tasks\[2\]\.circle\.ramp"):
        load_scenario("circle", ["tasks=" + json.dumps(_tasks_with_ramp(-1.0))])


def _tasks_with_ramp(ramp: float) -> list:
    tasks = [task.to_dict() for task in load_scenario("circle").tasks]
    tasks[2]["circle"]["ramp"] = ramp
    return tasks


# --------------------------------------------------------------------------- the metrics


def _synthetic_log(n: int = 1000) -> dict[str, np.ndarray]:
    t = np.arange(n) * 0.01
    x_mid = 0.5 + 0.25 * np.cos(2 * math.pi * t / 5.0)
    palm = np.zeros((n, 2, 3))
    palm[:, :, 0] = x_mid[:, None]
    palm[:, 0, 1], palm[:, 1, 1] = 0.2, -0.2
    target = palm.copy()
    target[:, 0, 2] += 0.003  # left palm 3 mm off in z, right exact
    tau = np.zeros((n, 19))
    tau[:, JOINT_NAMES.index("waist_pitch")] = 10.0 * x_mid  # Στ² = 100 x²
    tau[:, JOINT_NAMES.index("left_elbow")] = 2.0
    com = np.zeros((n, 3))
    desired = com.copy()
    desired[:, 0], desired[:, 2] = 0.03, 0.04  # 5 cm in x-z; y ignored
    desired[:, 1] = 1.0
    return {"t": t, "tau": tau, "palm": palm, "palm_target": target, "com": com, "com_desired": desired}


def test_circle_metrics_on_a_synthetic_log():
    log = _synthetic_log()
    t, x = log["t"], log["palm"][:, :, 0].mean(axis=1)
    window = (1.0, 6.0)
    inside = (t >= 1.0) & (t <= 6.0)
    m = circle_metrics(log, [window], JOINT_NAMES)
    tau2 = 100 * x**2 + 4.0
    assert m["tau2_mean_Nm2"] == pytest.approx(tau2[inside].mean())
    assert m["tau2_near_Nm2"] == pytest.approx(tau2[inside & (x < NEAR_X_M)].mean())
    assert m["tau2_far_Nm2"] == pytest.approx(tau2[inside & (x > FAR_X_M)].mean())
    assert m["tau2_near_Nm2"] < 100 * NEAR_X_M**2 + 4 < 100 * FAR_X_M**2 + 4 < m["tau2_far_Nm2"]
    assert m["tau2_min_Nm2"] == pytest.approx(tau2[inside].min())
    assert m["track_err_rms_m"] == pytest.approx(0.003 / math.sqrt(2))  # one palm of two is off
    assert m["com_err_rms_m"] == pytest.approx(0.05)
    assert m["tau2_near_by_joint_Nm2"]["left_elbow"] == pytest.approx(4.0)
    assert sum(m["tau2_far_by_joint_Nm2"].values()) == pytest.approx(m["tau2_far_Nm2"])


def test_metrics_leave_out_the_ticks_outside_the_turns():
    log = _synthetic_log()
    log["tau"][log["t"] < 1.0] = 1e3  # huge torques during the approach must not count
    assert circle_metrics(log, [(1.0, 6.0)], JOINT_NAMES)["tau2_mean_Nm2"] < 100


def test_the_turns_window_starts_after_the_smooth_start():
    config = load_scenario("circle")
    (begin, end), = circle_windows(config)
    circle = config.tasks[2].circle
    assert circle is not None
    assert begin == pytest.approx(1.0 + 2.0 + 0.5 + circle.ramp)
    assert end - begin == pytest.approx(circle.period * circle.turns) and circle.turns >= 3


# --------------------------------------------------------------------------- the two runs


@pytest.fixture(scope="module")
def compared(tmp_path_factory):
    """`heavylift compare circle` as a user runs it: BPB and BP, each a full run folder."""
    out = tmp_path_factory.mktemp("compare") / "circle"
    code = main(["compare", "circle", "--out", str(out)])
    runs = {}
    for planner in ("bpb", "bp"):
        folder = out / planner
        runs[planner] = (json.loads((folder / "summary.json").read_text()), load_log(folder / "log.npz"))
    return code, out, runs


def _turns(log: dict[str, np.ndarray]) -> np.ndarray:
    (begin, end), = circle_windows(load_scenario("circle"))
    return (log["t"] >= begin) & (log["t"] <= end)


def test_compare_writes_both_run_folders_and_the_fig5_comparison(compared):
    code, out, runs = compared
    assert code == 0
    for planner in ("bpb", "bp"):
        for name in ("log.npz", "config.yaml", "summary.json", "fig4_circle_tracking.png",
                     "fig5_consumed_torque.png", "fig7_zmp_com.png"):
            assert (out / planner / name).is_file(), (planner, name)
        summary = runs[planner][0]
        assert summary["success"] and summary["circle_complete"] and CIRCLE_KEYS <= set(summary)
        # all of the plan, no safe-state stop; the balance guard may slow the plan clock a little
        assert summary["sim_time_s"] == pytest.approx(28.0 + summary["guard_plan_lag_s"], abs=2e-3)
    for name in ("compare_overlay.png", "compare_fig5_consumed_torque.png", "compare_tau2_by_joint.png"):
        assert (out / name).read_bytes().startswith(b"\x89PNG")
    report = json.loads((out / "compare.json").read_text())
    bpb, bp = runs["bpb"][0], runs["bp"][0]
    assert report["ratios"]["tau2_near_ratio"] == pytest.approx(bpb["tau2_near_Nm2"] / bp["tau2_near_Nm2"])
    assert not [p for p in out.iterdir() if p.name.startswith(".")]


@pytest.mark.parametrize("planner, rms_limit", [("bpb", 0.010), ("bp", 0.018)])
def test_palms_track_the_circle(compared, planner, rms_limit):
    summary, log = compared[2][planner]
    turns = _turns(log)
    palm = log["palm"][turns].astype(float)
    radial = np.hypot(palm[:, :, 0] - 0.5, palm[:, :, 2] - 0.6) - 0.25
    assert summary["track_err_rms_m"] < rms_limit  # measured: BPB 7 mm, BP 13 mm
    assert np.sqrt(np.mean(radial**2)) < rms_limit and np.abs(palm[:, :, 1]).min() > 0.19
    # the whole circle is visited: x from 0.25 to 0.75, z from 0.35 to 0.85, within 2 cm
    assert palm[:, :, 0].min() < 0.27 and palm[:, :, 0].max() > 0.73
    assert palm[:, :, 2].min() < 0.37 and palm[:, :, 2].max() > 0.83


def test_palms_keep_the_fingers_forward_around_the_circle(compared):
    robot = RobotModel()
    for planner in ("bpb", "bp"):
        log = compared[2][planner][1]
        worst = 0.0
        for i in np.flatnonzero(_turns(log))[::100]:
            robot.update(log["q"][i].astype(float), np.zeros(19))
            for side in ("left", "right"):
                worst = max(worst, float(np.linalg.norm(orientation_error(robot.palm_rotation(side), FINGERS_FORWARD))))
        assert math.degrees(worst) < 7.0, planner  # measured: BPB 4.0°, BP 5.7°


def test_bpb_keeps_the_com_in_the_paper_ranges_up_to_our_robots_height(compared):
    """Fig. 4: CoM x 0 … 0.2 m, z 0.5 … 0.65 m. Our x follows eq. 1 up to x_t(0.75) = 0.234 m;
    our z cannot rise past the upright trunk's ≈ 0.58 m although eq. 2 asks 0.66 at the top."""
    summary, log = compared[2]["bpb"]
    assert -0.005 < summary["circle_com_x_min_m"] < 0.02
    assert 0.18 < summary["circle_com_x_max_m"] < float(BpbPlanner().x_target(0.75))
    assert 0.49 < summary["circle_com_z_min_m"] and summary["circle_com_z_max_m"] < 0.60
    assert np.nanmax(log["com_desired"][_turns(log), 2]) > 0.65


def test_neither_planner_tips_the_plate(compared):
    for planner in ("bpb", "bp"):
        summary = compared[2][planner][0]
        assert not summary["tipped"] and summary["max_plate_tilt_deg"] < 0.1
        assert summary["zmp_x_peak_m"] < 0.24 and summary["zmp_margin_min_m"] > 0.0


def test_bpb_saves_consumed_torque_near_the_origin_and_matches_bp_far(compared):
    """The paper's claim (Fig. 5): ≈ 40 % less Στ² near the origin, alike on the far side.
    The issue's targets: at least 30 % saving near, within 10 % far."""
    bpb, bp = compared[2]["bpb"][0], compared[2]["bp"][0]
    assert bpb["tau2_near_Nm2"] / bp["tau2_near_Nm2"] < 0.70
    assert abs(bpb["tau2_far_Nm2"] / bp["tau2_far_Nm2"] - 1.0) < 0.10
    assert bpb["tau2_mean_Nm2"] < bp["tau2_mean_Nm2"]


def test_the_waist_pitch_carries_the_near_origin_difference(compared):
    """BP holds the CoM forward (≈ 0.08 m) with the hands near: the waist carries the lean."""
    near = {p: compared[2][p][0]["tau2_near_by_joint_Nm2"] for p in ("bpb", "bp")}
    difference = {j: near["bp"][j] - near["bpb"][j] for j in JOINT_NAMES}
    assert difference["waist_pitch"] > 0.6 * sum(difference.values())


def test_bp_presses_the_elbows_on_their_flexion_limit_near_the_body(compared):
    """BP's forward CoM leans the trunk onto the hands near the body (x ≈ 0.27, z ≈ 0.70): the
    elbows run out of flexion there; BPB keeps them clear of it."""
    lower = RobotModel().joint_range[JOINT_NAMES.index("left_elbow"), 0]
    for planner, reaches in (("bp", True), ("bpb", False)):
        log = compared[2][planner][1]
        elbows = log["q"][_turns(log)][:, [JOINT_NAMES.index("left_elbow"), JOINT_NAMES.index("right_elbow")]]
        assert (elbows.min() < lower + 0.01) == reaches, planner
        # each strike on the stops is a step of the base F_z, a real load change that the
        # safety layer must not take for a sensor bias; measured: BP 40 N in one tick, BPB < 20 N
        steps = np.abs(np.diff(log["ft"][_turns(log), 2]))
        assert (steps.max() > 30.0) == reaches, planner


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("planners", ["bpb,foo", "bpb,bpb", ","])
def test_compare_rejects_bad_planner_lists_before_running(tmp_path, capsys, planners):
    out = tmp_path / "cmp"
    assert main(["compare", "circle", "--planners", planners, "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--planners" in err[0]
    assert not out.exists()


def test_compare_exits_1_when_a_run_fails_its_task(tmp_path, capsys):
    """A pick-up cut to a 0.2 s settle never lifts the box: the run folder is written, exit 1."""
    out = tmp_path / "cmp"
    code = main(["compare", "pickup", "--planners", "fixed", "--out", str(out),
                 "--set", "tasks=[{phase: settle, hold: 0.2}]", "--set", "estimator.tare_s=0.1"])
    assert code == 1 and "task failed" in capsys.readouterr().err
    assert json.loads((out / "fixed" / "summary.json").read_text())["success"] is False
    assert (out / "compare_overlay.png").is_file() and not (out / "compare_fig5_consumed_torque.png").exists()


def test_run_circle_prints_the_circle_rows_not_the_pickup_rows(tmp_path, capsys):
    """`heavylift run circle` shows what the circle is judged by (one short turn here), each row the
    summary's own number, and none of the pick-up's object rows."""
    import yaml

    with open(load_scenario("circle").source, encoding="utf-8") as f:
        scenario = yaml.safe_load(f)
    scenario["tasks"][2]["circle"].update(turns=1, ramp=0.0)
    path = tmp_path / "one_turn.yaml"
    path.write_text(yaml.safe_dump(scenario), encoding="utf-8")
    assert main(["run", str(path), "--out", str(tmp_path / "run"), "--no-plots", "--quiet"]) == 0
    out = capsys.readouterr().out
    summary = json.loads((tmp_path / "run" / "summary.json").read_text())
    rows = {line[:42].strip(): line[42:].strip() for line in out.splitlines() if line.startswith("  ")}
    assert rows["circle completed"] == "True"
    assert rows["Στ² over the turns, mean [N²m²]"] == f"{summary['tau2_mean_Nm2']:.0f}"
    assert rows["Στ² near, palms x < x_c − 0.3 d [N²m²]"] == f"{summary['tau2_near_Nm2']:.0f}"
    assert rows["Στ² far, palms x > x_c + 0.3 d [N²m²]"] == f"{summary['tau2_far_Nm2']:.0f}"
    assert rows["palm tracking error, RMS [m]"] == f"{summary['track_err_rms_m']:.4f}"
    assert rows["CoM error (x, z), RMS [m]"] == f"{summary['com_err_rms_m']:.4f}"
    assert rows["robot CoM x over the turns [m]"] == (f"{summary['circle_com_x_min_m']:.3f} … "
                                                      f"{summary['circle_com_x_max_m']:.3f}")
    # one turn through near and far: both sides were visited, and the far side costs more torque
    assert 0 < summary["tau2_near_Nm2"] < summary["tau2_far_Nm2"]
    assert not [label for label in rows if label.startswith("object")]
