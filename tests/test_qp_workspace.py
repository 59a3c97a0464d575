"""The QP controller's packed workspace (heavylift.core.control.qp.workspace) and the packed kernel calls
(heavylift.core.control.qp.kernel.fill_qp_packed, qp_torques_packed): one buffer, the same QP bit for bit."""

from __future__ import annotations

import numpy as np
import pytest

from heavylift.core.control.whole_body import GRAVITY, HandTargets
from heavylift.core.control.qp.kernel import fill_qp, fill_qp_packed, qp_torques, qp_torques_packed
from heavylift.core.control.qp.workspace import PAR_SIZE, SLOTS, QpWorkspace, slot_shapes
from qp_reference import pickup_qp_controller

SIDES = ("left", "right")


def test_slots_are_disjoint_views_that_tile_the_buffer() -> None:
    n, r, k = 19, 15, 32
    ws = QpWorkspace(n, r, k)
    shapes = slot_shapes(n, r, k)
    assert sum(int(np.prod(s)) for s in shapes.values()) == ws.data.size
    assert list(ws.index[7:10]) == [n, r, k] and ws.index[-1] == ws.data.size
    for i, name in enumerate(SLOTS):  # each slot where the index says, of its shape, in the buffer
        view = ws.view(name)
        assert view.shape == shapes[name] and view.flags.c_contiguous and np.shares_memory(view, ws.data)
        view[...] = i + 1.0
    for i in range(len(SLOTS)):  # nothing overwrote another slot
        start, end = ws.index[10 + i], ws.index[11 + i]
        assert np.all(ws.data[start:end] == i + 1.0)
    assert ws.par.shape == (PAR_SIZE,) and ws.rows.base is ws.index
    with pytest.raises(KeyError, match="no QP workspace slot"):
        ws.view("tau")


def _moving_controller(overrides: list[str], reach: float):
    """A pick-up QP controller two ticks into a moving state with a held load, its targets."""
    ctrl = pickup_qp_controller(overrides)
    robot = ctrl.robot
    rng = np.random.default_rng(5)
    home = robot.home_pose()
    fz = robot.mass * GRAVITY + 8.0 * GRAVITY
    states = [(home + rng.normal(0.0, 0.03, len(home)), rng.normal(0.0, 0.2, len(home))) for _ in range(3)]
    robot.update(*states[-1])
    targets = HandTargets(position={s: robot.palm_position(s) + np.array([reach, -reach, reach]) for s in SIDES},
                          velocity={s: np.zeros(3) for s in SIDES},
                          rotation={s: robot.palm_rotation(s).copy() for s in SIDES})
    for q, qdot in states[:2]:
        for side in SIDES:
            targets.velocity[side] = rng.normal(0.0, 0.05, 3)
        ctrl.references(q, qdot, fz, targets, 0.7)
        ctrl.mass_estimate, ctrl.load_mass = 8.0, 7.5
        ctrl.assemble(targets, 0.7)
    ctrl.references(*states[2], fz, targets, 0.7)
    ctrl.mass_estimate, ctrl.load_mass = 8.0, 7.5
    return ctrl, targets


@pytest.mark.parametrize("reach, overrides", [
    (0.05, ["controller.qp.torque_weight=1e-4"]),  # a squeeze that fits, a torque cost
    (0.05, ["controller.qp.effort_weight=3"]),  # a squeeze that fits, the effort Σ(τ_j/τ_max,j)²
    (0.6, ["controller.qp.load_feedforward=estimate"]),  # springs scaled down to the torque limits
])
def test_packed_call_fills_the_same_qp_and_torques_as_the_unpacked_kernel(reach: float, overrides: list[str]) -> None:
    """The controller's packed tick and fill_qp on separate copies of every array: H, f, A, the
    bounds, M_eff, the offset, the diagnostics and the torques agree bit for bit."""
    ctrl, targets = _moving_controller(overrides, reach)
    ws, robot, dyn = ctrl.workspace, ctrl.robot, ctrl.dynamics
    dyn.update(robot.qdot)
    share = 1.0 if ctrl.settings.load_feedforward == "estimate" else 0.7
    ws.par[2], ws.par[3] = 0.5 * share * ctrl.mass_estimate * GRAVITY, 0.5 * share * ctrl.mass_estimate
    ws.par[4] = 0.5 * ctrl.load_mass * GRAVITY
    ws.rows[3] = ws.rows[4] = 1
    copy = {name: ws.view(name).copy() for name in SLOTS}  # the unpacked arrays, before the call
    rows = ws.rows.copy()
    v = targets.velocity
    common = (robot.com, robot.palm_positions(), ctrl.com_desired)
    scale = fill_qp(robot.jacobian, copy["jac_prev"], robot.q, robot.qdot, ctrl._error, ctrl._rate, rows,
                    copy["par"], copy["gains"], copy["limits"], copy["stiffness"], copy["post_w"], copy["nnr"],
                    copy["joint_range"], dyn.mass_matrix, dyn.bias, *common, copy["com_prev"], v["left"], v["right"],
                    copy["v_prev"], ctrl.posture, copy["err"], copy["rate"], copy["bias"], copy["acc"], copy["post"],
                    copy["force"], copy["moment"], copy["spring"], copy["offset"], copy["M"], copy["H"], copy["f"],
                    copy["A"], copy["lower"], copy["upper"], copy["tau_w"])
    packed = fill_qp_packed(ws.data, ws.index, robot.jacobian, robot.q, robot.qdot, ctrl._error, ctrl._rate,
                            dyn.mass_matrix, dyn.bias, *common, v["left"], v["right"], ctrl.posture)
    assert packed == scale and (0.0 < scale < 1.0) == (reach > 0.5)
    assert np.abs(ws.H).max() > 0 and np.abs(ws.A[:robot.num_joints]).max() > 0
    for name in SLOTS:
        assert np.array_equal(ws.view(name), copy[name]), name
    assert ctrl.H is ws.H and ctrl.upper is ws.upper and ctrl.mass_matrix is ws.M  # the controller's own
    n = robot.num_joints
    x = np.random.default_rng(1).normal(0.0, 5.0, n)
    low, high = -robot.torque_limit, robot.torque_limit
    outs = [np.zeros(n) for _ in range(4)]
    qddot = np.zeros(n)
    assert qp_torques(copy["M"], x, copy["offset"], low, high, qddot, outs[0], outs[1], True)
    assert qp_torques_packed(ws.data, ws.index, x, low, high, outs[2], outs[3], True)
    assert np.array_equal(outs[0], outs[2]) and np.array_equal(outs[1], outs[3])
    assert np.array_equal(ws.qddot, x) and np.array_equal(qddot, x)
    assert np.all(np.abs(outs[3]) <= high) and np.allclose(outs[2], ws.M @ x + ws.offset, rtol=1e-12, atol=1e-9)
    bad = x.copy()
    bad[3] = np.nan
    before = outs[3].copy()
    assert not qp_torques_packed(ws.data, ws.index, bad, low, high, outs[2], outs[3], True)
    assert np.array_equal(outs[3], before)  # nothing written
