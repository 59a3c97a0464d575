"""docs/extending.md's worked examples, run: a toy planner, a toy controller and a toy screen, each
one file under tests/ plus one registry line, each running a short pick-up (pickup_quick's first
four segments, holds shortened) from a scenario that names it."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest
from toy_controller import PalmsOnlyController, PalmsOnlySettings
from toy_planner import HalfwayPlanner
from toy_screen import LIMIT_KG, OverloadScreen

from heavylift.analysis.metrics import summarize
from heavylift.core.control.registry import CONTROLLERS
from heavylift.core.planning.com_planners import PLANNER_CLASSES
from heavylift.core.safety.modes import SAFE
from heavylift.core.safety.screen_registry import SCREENS
from heavylift.exceptions import ConfigError
from heavylift.scenario.load import load_scenario
from heavylift.sim.runner import RunResult, run_scenario

#: pickup_quick cut short: settle, approach, squeeze and the first raise of 8 cm, ~8 s simulated
SHORT = ("tasks=[{phase: settle, hold: 1.0},"
         " {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 3.0, hold: 0.3},"
         " {phase: grasp, frame: object, left: [0.0, -0.15, 0.0], right: [0.0, 0.15, 0.0], move: 2.0, hold: 0.5},"
         " {phase: lift, raise: 0.08, move: 1.0, hold: 0.5, feedforward: true}]")


def short_run(*overrides: str) -> tuple[RunResult, dict[str, Any], dict[str, np.ndarray]]:
    result = run_scenario(load_scenario("pickup_quick", [SHORT, *overrides]))
    return result, summarize(result), result.log.arrays()


def test_a_toy_planner_is_one_file_and_one_registry_line(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ConfigError, match=r"planner\.kind"):  # not a kind until registered
        load_scenario("pickup_quick", ["planner.kind=halfway"])
    monkeypatch.setitem(PLANNER_CLASSES, "halfway", HalfwayPlanner)  # the registry line
    result, summary, log = short_run("planner.kind=halfway", "planner.u_x=0.18")
    assert summary["planner"] == "halfway"
    x_obj, x_t = log["x_obj"], log["com_target"][:, 0]
    # the logged target of the total CoM is the toy's rule of the logged object x, every tick
    np.testing.assert_allclose(x_t, np.minimum(0.5 * x_obj, 0.18), atol=1e-6)
    assert np.max(x_t) == pytest.approx(0.18, abs=1e-6)  # the box at 0.6 m: the bound holds it


def test_a_toy_controller_is_one_file_and_one_registry_line(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(CONTROLLERS, "palms_only", PalmsOnlyController)  # the registry line
    result, summary, log = short_run("controller.kind=palms_only", "safety.enabled=false")
    assert summary["controller"] == "palms_only"
    assert summary["palms_only_ticks"] == len(log["t"])  # its own summary key, one count a tick
    assert summary["qp_solver"] is None  # the other kinds' keys, null
    # it tracks the palms: at the end of the approach's hold both are within 2 cm of their targets
    t_end = next(t for t, phase in result.phase_starts if phase == "grasp")
    k = int(np.searchsorted(log["t"], t_end)) - 1
    error = np.linalg.norm(log["palm_model"][k] - log["palm_target"][k], axis=1)
    assert np.all(error < 0.02), error
    assert np.all(np.isfinite(log["mass_estimate"]))  # eq. 8's reference chain ran for it


def test_a_toy_controller_s_settings_are_read_from_its_settings_class(monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy's ``settings_class`` is the one place of its keys: once registered, the scenario has
    ``controller.palms_only.*`` with their defaults and ranges, and the controller gets them."""
    from heavylift.sim.runner import build_control_loop

    with pytest.raises(ConfigError, match=r"controller\.palms_only"):  # not a key until registered
        load_scenario("pickup_quick", ["controller.palms_only.spring_scale=0.5"])
    monkeypatch.setitem(CONTROLLERS, "palms_only", PalmsOnlyController)  # the registry line
    default = load_scenario("pickup_quick", ["controller.kind=palms_only"])
    assert default.controller.settings_of("palms_only") == PalmsOnlySettings()
    config = load_scenario("pickup_quick", ["controller.kind=palms_only", "controller.palms_only.spring_scale=0.5"])
    assert config.controller.settings_of("palms_only") == PalmsOnlySettings(spring_scale=0.5)
    assert config.to_dict()["controller"]["palms_only"] == {"spring_scale": 0.5}  # config.yaml keeps it
    ctrl = build_control_loop(config).loop.controller
    assert isinstance(ctrl, PalmsOnlyController)
    np.testing.assert_allclose(ctrl.tasks.stiffness[:6], 0.5 * np.asarray(config.controller.hand_stiffness))
    with pytest.raises(ConfigError, match=r"controller\.palms_only\.spring_scale.*\[0, 2\]"):
        load_scenario("pickup_quick", ["controller.palms_only.spring_scale=3"])
    monkeypatch.undo()  # unregistered: its keys go with it
    with pytest.raises(ConfigError, match=r"controller\.palms_only"):
        load_scenario("pickup_quick", ["controller.palms_only.spring_scale=0.5"])


def test_a_toy_screen_is_one_file_and_one_registry_line(monkeypatch: pytest.MonkeyPatch) -> None:
    with pytest.raises(ConfigError, match=r"safety\.screens"):  # not a screen until registered
        load_scenario("pickup_quick", ["safety.screens=[overload]"])
    monkeypatch.setitem(SCREENS, "overload", OverloadScreen)  # the registry line
    result, summary, log = short_run("safety.screens=[overload]")
    faults = [f for f in summary["faults"] if f["kind"] == "overload"]
    assert len(faults) == 1 and faults[0]["source"] == "ft"
    # the 8 kg box: the fault comes as the palms take more than LIMIT_KG of it, not before
    k = int(faults[0]["tick"])
    t, fz = log["t"], log["ft"][:, 2].astype(float)
    empty = fz[(t > 0.5) & (t < 1.0)].mean()  # the robot alone, as the tare saw it [N]
    over = fz - empty
    assert over[k] > LIMIT_KG * 9.81 - 2.0
    assert np.all(over[:k][t[:k] > 1.0] < LIMIT_KG * 9.81 + 2.0)
    assert log["safety_mode"][k] == SAFE and np.all(log["safety_mode"][:k] != SAFE)
    assert summary["success"] is False


def test_a_toy_task_is_one_file_and_one_registry_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """The toy task in eq. 8's list: its Jacobian is its error's derivative (finite differences),
    and eq. 8's torque grows by exactly Jᵀ(K·e − D·ė) of its row, the palm and CoM rows unchanged."""
    from toy_task import LevelPalmsTask

    from heavylift.core.control.whole_body import ControllerGains, HandTargets, WholeBodyController, default_tasks
    from heavylift.core.estimation.mass import MassEstimator
    from heavylift.core.model import RobotModel
    from heavylift.core.planning.com_planners import BpbPlanner, ZPlanner
    from heavylift.core.tasks.registry import TASK_CLASSES

    monkeypatch.setitem(TASK_CLASSES, "level_palms", LevelPalmsTask)  # the registry line
    robot, gains, task = RobotModel(), ControllerGains(), TASK_CLASSES["level_palms"]()
    rng = np.random.default_rng(11)
    q = robot.home_pose() + rng.normal(0.0, 0.1, robot.num_joints)
    qdot = rng.normal(0.0, 0.3, robot.num_joints)
    robot.update(q + 1e-6 * qdot, qdot)
    ahead = task.error(robot)
    robot.update(q, qdot)
    jac, err = task.jacobian(robot), task.error(robot)
    assert abs(err[0]) > 1e-3  # the random pose left the palms at different heights
    np.testing.assert_allclose(jac @ qdot, -(ahead - err) / 1e-6, rtol=1e-4, atol=1e-7)  # J·q̇ = ẋ = −ė
    targets = HandTargets(position={s: p + 0.02 for s, p in zip(("left", "right"), robot.palm_positions().copy())},
                          velocity={s: np.zeros(3) for s in ("left", "right")},
                          rotation={s: np.eye(3) for s in ("left", "right")})

    def tick(tasks: Any) -> np.ndarray:
        ctrl = WholeBodyController(robot, BpbPlanner(), ZPlanner(), gains, MassEstimator(robot.mass), 0.0,
                                   tasks=tasks)
        ctrl.step(q, qdot, robot.mass * 9.81, targets, 0.0)
        return ctrl.tau_unsaturated.copy()

    plain, with_task = tick(None), tick([*default_tasks(gains), task])
    robot.update(q, qdot)
    expected = plain + jac.T @ (np.asarray(task.stiffness) * err - np.asarray(task.damping) * (jac @ qdot))
    np.testing.assert_allclose(with_task, expected, rtol=1e-10, atol=1e-9)
