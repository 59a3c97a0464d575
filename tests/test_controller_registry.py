"""The controller registry (heavylift.core.control.registry), the protocol the loop, the log and the
safety layer ask (heavylift.core.control.protocol) and eq. 8's shared reference chain
(heavylift.core.control.reference_chain)."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.control.protocol import Controller
from heavylift.core.control.qp.controller import QpController
from heavylift.core.control.reference_chain import ReferenceChain
from heavylift.core.control.registry import CONTROLLERS, DEFAULT_CONTROLLER, summary_keys
from heavylift.core.control.whole_body import HandTargets, WholeBodyController
from heavylift.exceptions import ConfigError
from heavylift.scenario.load import load_scenario
from heavylift.scenario.schema import SCHEMA
from heavylift.sim.runner import build_control_loop

#: what the protocol declares (its annotations and methods): a registered class must have each
PROTOCOL_MEMBERS = [name for name in {**Controller.__annotations__, **vars(Controller)}
                    if not name.startswith("_")]


def test_the_schema_offers_the_registered_kinds_and_an_unknown_one_is_one_line_naming_them() -> None:
    assert list(CONTROLLERS) == ["jt", "qp"] and DEFAULT_CONTROLLER == "jt"
    assert SCHEMA["controller"]["kind"].default == DEFAULT_CONTROLLER
    with pytest.raises(ConfigError) as err:
        load_scenario("pickup_quick", ["controller.kind=lqr"])
    assert "controller.kind" in str(err.value) and "jt, qp" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("kind", sorted(CONTROLLERS))
def test_the_factory_builds_each_kind_from_the_registry(kind: str) -> None:
    ctrl = build_control_loop(load_scenario("pickup_quick", [f"controller.kind={kind}"])).loop.controller
    assert type(ctrl) is CONTROLLERS[kind] and ctrl.kind == kind
    missing = [name for name in PROTOCOL_MEMBERS if not hasattr(ctrl, name)]
    assert not missing, f"{kind} lacks the protocol's {missing}"
    assert isinstance(ctrl.chain, ReferenceChain)


def test_the_summary_has_every_registered_kinds_keys_and_the_qp_its_own() -> None:
    assert summary_keys() == QpController.summary_keys == ("qp_solver", "qp_solve_failures", "qp_relaxed_solves",
                                                                 "qp_solve_us")
    assert WholeBodyController.summary_keys == ()


def test_the_qp_margin_is_the_balance_watch_s_and_its_settings_the_nested_section() -> None:
    config = load_scenario("pickup_quick", ["controller.kind=qp", "controller.qp.effort_weight=7",
                                            "safety.balance.zmp_pause_margin_m=0.02"])
    ctrl = build_control_loop(config).loop.controller
    assert isinstance(ctrl, QpController)
    assert ctrl.settings.effort_weight == 7.0 and ctrl.settings.zmp_margin == 0.02


def test_the_chain_s_outputs_are_what_the_controller_reports() -> None:
    """Eq. 8's tick through the chain: the CoM reference the recorder logs is the chain's, the
    estimate the safety layer may hold is written back into the chain."""
    ctrl = build_control_loop(load_scenario("pickup_quick")).loop.controller
    robot = ctrl.robot
    q, qdot = robot.home_pose(), np.zeros(robot.num_joints)
    robot.update(q, qdot)
    palms = robot.palm_positions()
    rotations = robot.palm_rotations()
    targets = HandTargets(position={"left": palms[0].copy(), "right": palms[1].copy()},
                          velocity={"left": np.zeros(3), "right": np.zeros(3)},
                          rotation={"left": rotations[0].copy(), "right": rotations[1].copy()})
    ctrl.step(q, qdot, robot.mass * 9.81, targets, 0.0)
    chain = ctrl.chain
    assert ctrl.com_desired is chain.com_desired and np.all(np.isfinite(chain.com_desired))
    assert ctrl.x_obj == pytest.approx(0.5 * (palms[0][0] + palms[1][0]))
    ctrl.mass_estimate = 4.5
    assert chain.mass_estimate == 4.5
