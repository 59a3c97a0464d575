"""The fault-injection matrix: every sensor fault kind in every phase of the pick-up, seeded.

Each case runs a shipped scenario with one fault injected (:mod:`heavylift.core.safety.faults`) at a time
drawn from a window of the chosen phase, and checks what the safety layer
(:mod:`heavylift.core.safety`) did: was the fault detected, as which kind, how soon; did the plate
tip; did the object fall. The balance guard and the slip detector get their own cases (a box
too heavy to balance, a plate too small for the planner, a grasp too weak to hold).

``heavylift faults`` runs it and writes the table the README quotes.
"""

from __future__ import annotations

import json
import math
import statistics
from collections.abc import Mapping
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from heavylift.scenario.load import load_scenario
from heavylift.analysis.metrics import summarize
from heavylift.sim.runner import run_scenario

#: Where in the pick-up the faults strike: (label, scenario, start window [s], changes).
#: pickup: approach 1–5 s, grasp 5–8.5 s, lift 8.5–19.5 s (the palms take the weight 9–11.5 s),
#: hold from 19.5 s. pickup_quick: the box comes up in 1 s from 8.5 s, ε jumps to 1.
WINDOWS: tuple[tuple[str, str, tuple[float, float], Mapping[str, Any]], ...] = (
    ("pickup: reaching", "pickup", (2.0, 3.5), {}),
    ("pickup: taking the weight", "pickup", (9.8, 11.2), {}),
    ("pickup: holding 20 kg", "pickup", (20.0, 21.0), {}),
    # the measured-ZMP watch of the balance guard slows this 1 s lift where its ZMP nears the plate's
    # edge (it aborted the 12 kg version at ~8.75 s), which would move the faults within the load
    # transfer: off here, so that the matrix checks the sensor screens in the quick-lift regime
    ("pickup_quick: quick lift", "pickup_quick", (8.8, 9.6), {"safety.balance.zmp_watch": False}),
)
#: The injected faults: (label, fault mapping without its start).
FAULTS: tuple[tuple[str, dict[str, Any]], ...] = (
    ("ft dropout", {"sensor": "ft", "kind": "dropout"}),
    ("ft stuck", {"sensor": "ft", "kind": "stuck"}),
    ("ft NaN", {"sensor": "ft", "kind": "nan", "channel": "all"}),
    ("ft bias +80 N", {"sensor": "ft", "kind": "bias", "channel": "fz", "value": 80.0}),
    ("encoder NaN", {"sensor": "encoder", "kind": "nan", "joint": "random"}),
    ("encoder jump 0.1 rad", {"sensor": "encoder", "kind": "offset", "joint": "random", "value": 0.1}),
)
#: Lifts the robot must refuse or abort: (label, scenario, changes, expected event kind).
GUARD_CASES: tuple[tuple[str, str, Mapping[str, Any], str], ...] = (
    ("60 kg box at x 0.6 m", "pickup", {"object.mass": 60}, "balance"),
    ("plate radius 0.125 m, u_x 0.25 m", "pickup", {"plate.radius": 0.125, "planner.u_x": 0.25}, "balance"),
    ("grasp too weak for 20 kg (squeeze 8 cm past the faces)", "pickup_weak_grasp", {}, "slip"),
)


@dataclass
class CaseResult:
    """One run of the matrix."""

    window: str
    fault: str
    scenario: str
    seed: int
    expected: str  # the safety layer's kind that should be recorded
    injected_at: float  # [s] (nan for the guard cases)
    injected: str  # the fault as drawn
    detected: bool
    detected_as: list[str] = field(default_factory=list)  # every kind recorded, in order
    detection_s: float = math.nan  # from injection to the first record of the expected kind [s]
    false_faults: int = 0  # records before the injection
    tipped: bool = False
    max_tilt_deg: float = 0.0
    dropped: bool = False
    object_drop_m: float = 0.0
    held_at_end: bool = False
    mass_estimate_kg: float = math.nan  # at the end of the run
    success: bool = False
    reason: str | None = None


def _fault_change(fault: dict[str, Any], window: tuple[float, float]) -> dict[str, Any]:
    return {"faults": [dict(fault, start=[window[0], window[1]])]}


def run_case(window: str, fault: str, scenario: str, changes: Mapping[str, Any], seed: int,
             expected: str) -> CaseResult:
    """Simulate one case and judge it."""
    config = load_scenario(scenario, changes, seed=seed)
    summary = summarize(run_scenario(config))
    records = summary["faults"]
    injected = summary["faults_injected"]
    start = injected[0]["start_s"] if injected else math.nan
    after = [r for r in records if not (r["time_s"] < start)]
    hits = [r for r in after if r["kind"] == expected]
    return CaseResult(
        window=window, fault=fault, scenario=scenario, seed=seed, expected=expected, injected_at=start,
        injected=injected[0]["description"] if injected else "", detected=bool(hits),
        detected_as=[r["kind"] for r in records],
        detection_s=(hits[0]["time_s"] - start) if hits and injected else (hits[0]["time_s"] if hits else math.nan),
        false_faults=sum(1 for r in records if r["time_s"] < start),
        tipped=bool(summary["tipped"] or summary["stopped_early"]), max_tilt_deg=summary["max_plate_tilt_deg"],
        dropped=bool(summary.get("dropped", False)), object_drop_m=summary.get("object_drop_m", 0.0),
        held_at_end=bool(summary.get("held_at_end", False)), mass_estimate_kg=summary["mass_estimate_kg"],
        success=summary["success"], reason=summary["reason"],
    )


def matrix_cases(seed: int = 0) -> list[tuple[str, str, str, Mapping[str, Any], int, str]]:
    """Every case: (window, fault, scenario, changes, seed, expected kind)."""
    from heavylift.core.safety.faults import DETECTED_AS

    cases: list[tuple[str, str, str, Mapping[str, Any], int, str]] = []
    for i, (window, scenario, span, extra) in enumerate(WINDOWS):
        for j, (label, fault) in enumerate(FAULTS):
            expected = DETECTED_AS[(fault["sensor"], fault["kind"])]
            cases.append((window, label, scenario, {**extra, **_fault_change(fault, span)},
                          seed * 1000 + 10 * i + j, expected))
    for label, scenario, changes, expected in GUARD_CASES:
        cases.append(("balance and slip", label, scenario, changes, seed, expected))
    return cases


def run_matrix(seed: int = 0, workers: int = 2) -> list[CaseResult]:
    """Run every case of :func:`matrix_cases`, ``workers`` at a time (results in case order)."""
    cases = matrix_cases(seed)
    if workers <= 1:
        return [run_case(*case) for case in cases]
    from heavylift.io.outputs import process_pool

    with process_pool(workers) as pool:
        futures = [pool.submit(run_case, *case) for case in cases]
        return [f.result() for f in futures]


def aggregate(results: list[CaseResult]) -> dict[str, Any]:
    """The matrix's headline numbers."""
    injected = [r for r in results if math.isfinite(r.injected_at)]
    by_fault: dict[str, list[float]] = {}
    for r in injected:
        if r.detected:
            by_fault.setdefault(r.fault, []).append(r.detection_s)
    return {
        "runs": len(results),
        "faults_injected": len(injected),
        "faults_detected": sum(r.detected for r in injected),
        "false_faults": sum(r.false_faults for r in results),
        "guard_cases": len(results) - len(injected),
        "guard_cases_caught": sum(r.detected for r in results if not math.isfinite(r.injected_at)),
        "tips": sum(r.tipped for r in results),
        "drops_over_5cm": sum(r.dropped for r in results),
        "detection_ms": {name: {"min": 1e3 * min(v), "median": 1e3 * statistics.median(v), "max": 1e3 * max(v),
                                "n": len(v)} for name, v in by_fault.items()},
    }


def markdown(results: list[CaseResult]) -> str:
    """The README's tables: headline figures, detection times per fault, and every run."""
    agg = aggregate(results)
    lines = [
        "| runs | faults injected | faults detected | false faults | guard cases caught | tips | drops > 5 cm |",
        "|---|---|---|---|---|---|---|",
        f"| {agg['runs']} | {agg['faults_injected']} | {agg['faults_detected']} | {agg['false_faults']} | "
        f"{agg['guard_cases_caught']} of {agg['guard_cases']} | {agg['tips']} | {agg['drops_over_5cm']} |",
        "",
        "| fault | detected as | detection time min / median / max [ms] |",
        "|---|---|---|",
    ]
    expected = {r.fault: r.expected for r in results}
    for name, d in agg["detection_ms"].items():
        if name in dict(FAULTS):
            lines.append(f"| {name} | `{expected[name]}` | {d['min']:.0f} / {d['median']:.0f} / {d['max']:.0f} |")
    lines += ["", "| phase | fault | injected | recorded | detection [ms] | max tilt [deg] | drop [m] |",
              "|---|---|---|---|---|---|---|"]
    for r in results:
        when = f"{r.injected_at:.3f} s" if math.isfinite(r.injected_at) else "—"
        ms = f"{1e3 * r.detection_s:.0f}" if math.isfinite(r.injected_at) and r.detected else (
            f"at {r.detection_s:.2f} s" if r.detected else "**missed**")
        lines.append(f"| {r.window} | {r.fault} | {when} | {', '.join(r.detected_as) or '—'} | {ms} | "
                     f"{r.max_tilt_deg:.2f} | {r.object_drop_m:.3f} |")
    return "\n".join(lines) + "\n"


def write_matrix(results: list[CaseResult], out_dir: Path) -> None:
    """Write ``fault_matrix.json`` and ``fault_matrix.md`` into ``out_dir`` (each file atomically)."""
    from heavylift.io.outputs import check_output_dir, ensure_folder, write_atomically

    out_dir = ensure_folder(check_output_dir(out_dir, "faults"), "faults")
    payload = {"summary": aggregate(results), "runs": [asdict(r) for r in results]}
    for name, text in (("fault_matrix.json", json.dumps(payload, indent=2, default=str) + "\n"),
                       ("fault_matrix.md", markdown(results))):
        write_atomically(out_dir / name, text)
