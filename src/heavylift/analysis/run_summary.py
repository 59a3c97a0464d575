"""The run summary as a typed record: :class:`RunSummary`, one field per key of ``summary.json``,
declared here once, in the order the file holds them.

:func:`heavylift.analysis.metrics.summarize` produces it; the run folder's writer
(:mod:`heavylift.studies.runs`) writes :meth:`RunSummary.to_dict`, and the readers (sweeps, charts,
tuning, ``report.html``) read its fields, or its keys: a :class:`RunSummary` is a read-only mapping
of the keys the run has (a key the run does not have, e.g. ``object_lift_m`` of a run without a
box, is :data:`ABSENT`, and not in the mapping, nor in the file). A key that is not declared here
is an error where the summary is made, so the keys a run can have are this module's fields and
the keys each registered controller declares (its class's ``summary_keys``: a new controller's
keys live in its own file).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

from heavylift.core.control.registry import summary_keys as controller_summary_keys


class _Absent:
    """The value of a key a run does not have (see the module docstring)."""

    _instance: _Absent | None = None

    def __new__(cls) -> _Absent:
        if cls._instance is None:
            cls._instance = super().__new__(cls)
        return cls._instance

    def __repr__(self) -> str:
        return "ABSENT"

    def __reduce__(self) -> str:  # one instance across pickling (worker processes)
        return "ABSENT"


#: A key the run does not have.
ABSENT: Any = _Absent()


@dataclass(frozen=True)
class RunSummary(Mapping[str, Any]):
    """What a run achieved (every key of ``summary.json``, [units] in the key's suffix: ``_m``, ``_s``,
    ``_kg``, ``_deg``, ``_Nm2`` [N²·m²], ``_pct`` [%], ``_us`` [µs]). Groups in file order: the run and
    its balance; the box (a run with one); the circle (Sec. 4.2: Figs. 4-5); the friction study (the
    Table 2 experiment); the load estimate (issue 19); the controller's torque and reach; the
    safety layer; the controller and its clock; ``--realtime``."""

    # the run, its balance (support, ZMP, tilt) and its mass estimate
    scenario: str = ABSENT
    planner: str = ABSENT
    seed: int = ABSENT
    robot: str = ABSENT
    support: str = ABSENT
    success: bool = ABSENT
    tipped: bool = ABSENT
    stopped_early: bool = ABSENT
    max_plate_tilt_deg: float = ABSENT
    support_radius_m: float = ABSENT
    zmp_x_peak_m: float = ABSENT
    zmp_margin_min_m: float = ABSENT
    zmp_margin_min_raw_m: float = ABSENT
    rim_lift_max_mm: float = ABSENT
    rocked: bool = ABSENT
    torque_limit_ticks_pct: float = ABSENT
    mass_true_kg: float = ABSENT
    mass_estimate_kg: float = ABSENT
    com_x_final_m: float = ABSENT
    com_x_min_m: float = ABSENT
    com_x_max_m: float = ABSENT
    sim_time_s: float = ABSENT
    wall_time_s: float = ABSENT
    real_time_factor: float = ABSENT
    zmp_contact_x_peak_m: float = ABSENT
    floor_cop_margin_min_m: float = ABSENT
    # the box (object.present)
    object_lift_m: float = ABSENT
    object_slip_m: float = ABSENT
    held_at_end: bool = ABSENT
    mass_error_pct: float = ABSENT
    object_target_m: list[float] = ABSENT
    object_target_error_m: float = ABSENT
    object_at_target: bool = ABSENT
    # the circle (heavylift.analysis.metrics.circle_metrics)
    circle_time_s: float = ABSENT
    tau2_mean_Nm2: float = ABSENT
    tau2_near_Nm2: float = ABSENT
    tau2_far_Nm2: float = ABSENT
    tau2_min_Nm2: float = ABSENT
    tau2_max_Nm2: float = ABSENT
    track_err_rms_m: float = ABSENT
    track_err_max_m: float = ABSENT
    com_err_rms_m: float = ABSENT
    circle_com_x_min_m: float = ABSENT
    circle_com_x_max_m: float = ABSENT
    circle_com_z_min_m: float = ABSENT
    circle_com_z_max_m: float = ABSENT
    tau2_near_by_joint_Nm2: dict[str, float] = ABSENT
    tau2_far_by_joint_Nm2: dict[str, float] = ABSENT
    circle_complete: bool = ABSENT
    # the friction study (heavylift.analysis.friction_metrics.friction_summary)
    friction_enabled: bool = ABSENT
    friction_compensation: bool = ABSENT
    friction_held_time_s: float = ABSENT
    friction_held_com_err_mean_m: float = ABSENT
    friction_held_com_err_max_m: float = ABSENT
    com_x_err_mean_m: float = ABSENT
    com_x_err_max_m: float = ABSENT
    # the load estimate (heavylift.analysis.load_eval.load_summary)
    zmp_y_margin_min_m: float = ABSENT
    load_com_true_m: list[float] = ABSENT
    load_com_estimate_m: list[float] = ABSENT
    load_com_error_m: float = ABSENT
    mass_error_lift_max_pct: float = ABSENT
    mass_error_lift_max_at_s: float = ABSENT
    controller_mass_error_lift_max_pct: float = ABSENT
    controller_mass_error_lift_max_at_s: float = ABSENT
    # the controller's torque and reach (heavylift.analysis.controller_metrics.controller_metrics)
    tau2_mean_run_Nm2: float = ABSENT
    tau2_mean_hold_Nm2: float = ABSENT
    reach_palm_err_rms_m: float = ABSENT
    reach_com_x_err_rms_m: float = ABSENT
    # the safety layer (heavylift.analysis.metrics.add_safety_summary)
    faults: list[dict[str, Any]] = ABSENT
    faults_injected: list[dict[str, Any]] = ABSENT
    aborted: bool = ABSENT
    torque_rate_limited_ticks: int = ABSENT
    guard_margin_min_m: float = ABSENT
    guard_zmp_margin_min_m: float = ABSENT
    guard_plan_lag_s: float = ABSENT
    guard_slowed_s: float = ABSENT
    guard_paused_s: float = ABSENT
    ft_load_steps: int = ABSENT
    lift_check: dict[str, Any] | None = ABSENT
    object_drop_m: float = ABSENT
    dropped: bool = ABSENT
    reason: str | None = ABSENT
    # the controller and its clock (heavylift.analysis.metrics.add_controller_summary)
    controller: str = ABSENT
    # here, in the file: each registered controller's own keys (its ``summary_keys``: the QP's
    # ``qp_solver``, ``qp_solve_failures``, ``qp_solve_us``), declared by the controller's class in
    # heavylift.core.control.registry, null in a run of another kind (``controller_keys``)
    controller_tick_us: dict[str, float] = ABSENT
    # heavylift run --realtime
    realtime: dict[str, Any] = ABSENT
    #: the registered controllers' keys and values, in the registry's order (see ``controller``)
    controller_keys: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    @classmethod
    def from_dict(cls, data: Mapping[str, Any]) -> RunSummary:
        """From a mapping of its keys (any subset); a key not declared here is a ``KeyError``."""
        declared = controller_summary_keys()
        unknown = [k for k in data if k not in SUMMARY_KEYS and k not in declared]
        if unknown:
            raise KeyError(f"not a key of the run summary (heavylift.analysis.run_summary) nor of a "
                           f"registered controller: {unknown[0]!r}")
        own = {k: v for k, v in data.items() if k in SUMMARY_KEYS}
        return cls(**own, controller_keys={k: data[k] for k in declared if k in data})

    def to_dict(self) -> dict[str, Any]:
        """The keys the run has, in ``summary.json``'s order (values as they are: NaN stays NaN)."""
        return dict(self._items())

    def _items(self) -> Iterator[tuple[str, Any]]:
        for key in SUMMARY_KEYS:
            value = getattr(self, key)
            if value is not ABSENT:
                yield key, value
            if key == "controller":
                yield from self.controller_keys.items()

    def replace(self, **changes: Any) -> RunSummary:
        """A copy with ``changes`` (a key set to :data:`ABSENT` is dropped)."""
        own = {k: v for k, v in changes.items() if k in SUMMARY_KEYS}
        extra = {k: v for k, v in changes.items() if k not in SUMMARY_KEYS}
        if extra:
            merged = {**self.controller_keys, **extra}
            own["controller_keys"] = {k: v for k, v in merged.items() if v is not ABSENT}
        return dataclasses.replace(self, **own)

    def __getitem__(self, key: str) -> Any:
        value = getattr(self, key, ABSENT) if key in SUMMARY_KEYS else self.controller_keys.get(key, ABSENT)
        if value is ABSENT:
            raise KeyError(key)
        return value

    def __iter__(self) -> Iterator[str]:
        return (k for k, _ in self._items())

    def __len__(self) -> int:
        return sum(1 for _ in self)


#: Every key a run summary may have, in ``summary.json``'s order.
SUMMARY_KEYS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(RunSummary) if f.name != "controller_keys")
