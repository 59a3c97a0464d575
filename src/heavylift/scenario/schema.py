"""The scenario schema: every field with its default, type and valid range (:data:`SCHEMA`), in one
place. :mod:`heavylift.scenario.load` validates a YAML file against it; the README's bounds table
is generated from it."""

from __future__ import annotations

import re
from dataclasses import dataclass
from typing import Any, Callable

Check = Callable[[Any], bool]


@dataclass(frozen=True)
class Field:
    """One leaf of the schema: a default, the accepted type, a range check and its wording."""

    default: Any
    kind: type | tuple[type, ...]
    check: Check | None = None
    rule: str = ""
    length: int | None = None  # for fixed-length numeric lists


def number(default: float, check: Check | None = None, rule: str = "") -> Field:
    return Field(float(default), (int, float), check, rule)


def positive(default: float) -> Field:
    return number(default, lambda v: v > 0, "> 0")


def non_negative(default: float) -> Field:
    return number(default, lambda v: v >= 0, ">= 0")


def vector(default: list[float], length: int, check: Check | None = None, rule: str = "") -> Field:
    return Field([float(v) for v in default], list, check, rule, length)


def up_to(default: float, hi: float, unit: str = "") -> Field:
    """A number in (0, hi]: the upper bound is what a physical run can have (README, "Bounds")."""
    return number(default, lambda v: 0 < v <= hi, f"in (0, {hi:g}]{unit}")


def between(default: float, lo: float, hi: float, unit: str = "") -> Field:
    return number(default, lambda v: lo <= v <= hi, f"in [{lo:g}, {hi:g}]{unit}")


def gains(default: list[float], hi: float) -> Field:
    return vector(default, len(default), lambda v: min(v) >= 0 and max(v) <= hi, f"all in [0, {hi:g}]")


#: A scenario name becomes a folder name (runs/NAME-PLANNER-seedN): one path component, no more.
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}")


def _single_folder_name(name: str) -> bool:
    return bool(NAME_PATTERN.fullmatch(name)) and ".." not in name


PLANNER_KINDS = ("bpb", "bp", "fixed", "none")


CONTROLLER_KINDS = ("jt", "qp")


QP_SOLVERS = ("daqp", "proxqp", "quadprog")  # dense qpsolvers back-ends (heavylift.core.qp_controller)


SCHEMA: dict[str, Any] = {
    "name": Field("pickup", str, _single_folder_name,
                  "a single folder name: 1-64 letters, digits, '.', '_' or '-' (no '/', no '..')"),
    "description": Field("", str),
    "seed": Field(0, int, lambda v: 0 <= v < 2**32, "in [0, 2**32)"),
    "robot": {
        # empty: the shipped robot; robot_gripper: its Table 2 gripper variant; or an MJCF path
        "model": Field("", str),
        "mass_error_kg": number(0.0, lambda v: abs(v) < 20, "between -20 and 20"),
    },
    "plate": {
        "radius": between(0.25, 0.05, 2.0, " m"),
        "thickness": between(0.02, 0.002, 0.5, " m"),
        "mass": between(10.0, 0.1, 1000.0, " kg"),
        "rim_contacts": Field(48, int, lambda v: 8 <= v <= 512, "in [8, 512]"),
        "friction": between(0.8, 0.01, 10.0),
    },
    "object": {
        "present": Field(True, bool),
        "mass": between(20.0, 0.01, 1000.0, " kg"),
        "size": vector([0.20, 0.30, 0.20], 3, lambda v: min(v) >= 0.01 and max(v) <= 2, "all in [0.01, 2] m"),
        "x": between(0.60, -20.0, 20.0, " m (and within the arms' reach)"),
        "y": between(0.0, -20.0, 20.0, " m (and within the arms' reach)"),
        "z": up_to(0.20, 5.0, " m"),
        "friction": between(0.6, 0.01, 10.0),
        # where the mass sits, from the box centre in the box frame [m] (checked against size below)
        "com_offset": vector([0.0, 0.0, 0.0], 3, lambda v: max(abs(x) for x in v) <= 1.0, "all in [-1, 1] m"),
    },
    "planner": {
        "kind": Field("bpb", str, lambda v: v in PLANNER_KINDS, f"one of {', '.join(PLANNER_KINDS)}"),
        # eq. 1's bound; omitted: the plate radius less planner.margin (resolved by load_scenario)
        "u_x": Field(None, (int, float), lambda v: 0 < v <= 5.0, "in (0, 5] m"),
        "margin": between(0.02, 0.0, 1.0, " m"),
        "s_x": between(0.56, -5.0, 5.0, " m"),
        "k_x": up_to(0.14, 5.0, " m"),
        "p": up_to(0.30, 10.0),
        "n": up_to(20.0, 1000.0),
        "x_fixed": between(0.0, -5.0, 5.0, " m"),
        "u_z": between(0.70, -5.0, 5.0, " m"),
        "l_z": between(0.30, -5.0, 5.0, " m"),
        "s_z": between(0.40, -5.0, 5.0, " m"),
        "k_z": up_to(0.40, 5.0, " m"),
        "tau": between(0.5, 0.0, 60.0, " s"),
        "mass_compensation": Field(True, bool),
        # eq. 4 in y with the estimated load CoM y: the total CoM over the support centre (issue 19)
        "y_compensation": Field(False, bool),
    },
    "estimator": {
        "cutoff_hz": up_to(2.0, 500.0, " Hz (and below half the control rate)"),
        "tare_s": up_to(1.0, 60.0, " s"),
        # eq. 4 (x) with the estimated load CoM instead of the palms' midpoint (issue 19)
        "load_com": Field(False, bool),
        # the controller's mass from the momentum-corrected load estimator, not F_z alone (issue 19)
        "momentum": Field(False, bool),
    },
    "sensor": {
        "ft_noise_std": between(0.0, 0.0, 1000.0, " N"),
        "ft_bias_z": between(0.0, -10000.0, 10000.0, " N"),
    },
    "controller": {
        "hand_stiffness": gains([3000, 1000, 3000, 150, 150, 150], 1e6),
        "hand_damping": gains([150, 80, 150, 6, 6, 6], 1e5),
        "com_stiffness": gains([6000, 1000, 1500], 1e6),
        "com_damping": gains([600, 150, 200], 1e5),
        "joint_damping": between(2.0, 0.0, 1000.0, " N·m·s/rad"),
        "posture_stiffness": between(5.0, 0.0, 1e4, " N·m/rad"),
        "feedforward_ramp_s": between(1.0, 0.0, 60.0, " s"),
        # eq. 8's feed-forward ε·g_obj split between the palms by the lever rule (issue 19)
        "lever_split": Field(True, bool),
        # jt: eq. 8 (the paper); qp: the constrained QP whole-body controller (heavylift.core.qp_controller)
        "kind": Field("jt", str, lambda v: v in CONTROLLER_KINDS, f"one of {', '.join(CONTROLLER_KINDS)}"),
        "qp_solver": Field("daqp", str, lambda v: v in QP_SOLVERS, f"one of {', '.join(QP_SOLVERS)}"),
        "qp_palm_kp": between(400.0, 0.0, 1e5, " 1/s²"),
        "qp_palm_kd": between(40.0, 0.0, 1e4, " 1/s"),
        "qp_palm_rot_kp": between(400.0, 0.0, 1e5, " 1/s²"),
        "qp_palm_rot_kd": between(40.0, 0.0, 1e4, " 1/s"),
        "qp_com_kp": between(100.0, 0.0, 1e5, " 1/s²"),
        "qp_com_kd": between(20.0, 0.0, 1e4, " 1/s"),
        "qp_posture_kp": between(25.0, 0.0, 1e5, " 1/s²"),
        "qp_posture_kd": between(10.0, 0.0, 1e4, " 1/s"),
        "qp_palm_weight": between(1.0, 0.0, 1e6),
        "qp_com_weight": vector([1.0, 1.0, 0.05], 3, lambda v: min(v) >= 0 and max(v) <= 1e6,
                                "all in [0, 1e+06]"),  # x, y, z
        "qp_posture_weight": up_to(1e-3, 1e6),
        "qp_torque_weight": between(0.0, 0.0, 1e6),
        "qp_polygon_sides": Field(32, int, lambda v: 3 <= v <= 256, "in [3, 256]"),
        "qp_horizon_s": up_to(0.1, 10.0, " s"),
        "qp_joint_velocity": up_to(4.0, 100.0, " rad/s"),
        "qp_squeeze_deadband": between(0.01, 0.0, 1.0, " m"),
        "qp_load_cutoff_hz": up_to(30.0, 500.0, " Hz"),
        "qp_zmp_observer_hz": between(0.0, 0.0, 500.0, " Hz"),  # 0: off
        "qp_zmp_observer_limit": between(0.05, 0.0, 1.0, " m"),
        "qp_torque_headroom": number(0.9, lambda v: 0 < v <= 1, "in (0, 1]"),
        "qp_load_feedforward": Field("epsilon", str, lambda v: v in ("estimate", "epsilon"), "estimate or epsilon"),
    },
    "simulation": {
        "timestep": between(0.001, 0.0001, 0.005, " s"),
        "log_every": Field(1, int, lambda v: 1 <= v <= 1000, "in [1, 1000]"),
    },
    # joint friction of the plant and the controller's compensator (heavylift.core.friction)
    "friction": {
        "enabled": Field(False, bool),
        "static_pct": number(3.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"),
        "coulomb_pct": number(2.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit"),
        "viscous_pct": number(1.0, lambda v: 0 <= v < 100, "in [0, 100) % of the torque limit per rad/s"),
        "stribeck_velocity": positive(0.02),
    },
    "friction_compensation": {
        "enabled": Field(False, bool),
        "scale": number(0.9, lambda v: 0 <= v <= 1, "in [0, 1]"),
        "velocity_band": positive(0.005),
        "torque_band": positive(0.1),
        "viscous": Field(True, bool),
    },
    "success": {
        "target_tolerance_m": up_to(0.05, 1.0, " m"),  # the object's centre this close to its last lift target
        "min_lift_m": between(0.0, 0.0, 5.0, " m"),  # an optional extra rule (0: none): the object rose this much
        "max_tilt_deg": up_to(2.0, 90.0, " deg"),
        "max_rim_lift_mm": up_to(1.0, 100.0, " mm"),  # the plate's rim left the floor by more: "rocked"
    },
    "tasks": Field([], list),
    # the safety layer between controller and actuators (heavylift.core.safety); units in SafetySettings
    "safety": {
        "enabled": Field(True, bool),
        "hold_after_fault_s": up_to(3.0, 600.0, " s"),
        "holding_kg": positive(2.0),
        "limits": {
            "joint_overtravel_rad": non_negative(0.05),
            "joint_velocity": positive(5.0),
            "torque_rate": positive(40.0),
            "safe_damping": non_negative(3.0),
        },
        "encoder": {
            "range_tolerance_rad": non_negative(0.3),
            "rate_max": positive(20.0),
        },
        "ft": {
            "force_range_n": positive(2500.0),
            "torque_range_nm": positive(400.0),
            "step_force_n": positive(40.0),
            "step_torque_nm": positive(20.0),
            "step_flat_force_n": positive(20.0),
            "step_flat_torque_nm": positive(10.0),
            "step_ticks": Field(10, int, lambda v: v >= 2, ">= 2"),
            "dropout_ticks": Field(5, int, lambda v: v >= 1, ">= 1"),
            "stuck_ticks": Field(50, int, lambda v: v >= 2, ">= 2"),
            # a step while grasping or lifting that the palm spring forces follow is a load, not a bias
            "step_load_window_s": up_to(0.3, 10.0, " s"),
            "step_load_fraction": number(0.5, lambda v: 0 < v <= 1, "in (0, 1]"),
        },
        "balance": {
            "enabled": Field(True, bool),
            "min_margin_m": non_negative(0.03),
            "com_x_min": number(-0.12),
            "persist_s": positive(0.25),
            # the measured (F/T) ZMP watched during the motion: slow, pause, resume, abort
            "zmp_watch": Field(True, bool),
            "zmp_filter_s": up_to(0.02, 5.0, " s"),
            "zmp_slow_margin_m": between(0.025, 0.0, 1.0, " m"),
            "zmp_pause_margin_m": between(0.015, 0.0, 1.0, " m"),
            "zmp_abort_margin_m": between(0.0, -1.0, 1.0, " m"),
            "pause_max_s": up_to(3.0, 600.0, " s"),
        },
        "slip": {
            "enabled": Field(True, bool),
            "change_fraction": number(0.15, lambda v: 0 < v < 1, "in (0, 1)"),
            "settle_s": positive(0.5),
            "persist_s": positive(0.25),
        },
        "abort": {
            "min_move_s": positive(1.0),
            "pause_s": non_negative(0.5),
        },
    },
    # sensor faults injected into the plant (heavylift.core.faults): a list of mappings
    "faults": Field([], list),
    "source": Field("", str),  # filled in by load_scenario: where the scenario came from
}


SEGMENT_KEYS = {"phase", "left", "right", "frame", "move", "hold", "raise", "circle", "feedforward", "grip"}


#: Values of a task segment's ``grip`` key: the gripper command from the segment's start on.
GRIP_COMMANDS = ("open", "close")
