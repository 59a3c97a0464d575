"""Issue 19's comparison: the load estimate used (eq. 4 with the load CoM, the CoM y task, the
lever-rule split, the momentum-corrected mass) against the paper's assumption (palms' midpoint,
half and half), on pickup_offset, pickup_offset_long and the centred pickup.

    uv run python examples/load_compare.py [OUT_DIR]

Runs six scenarios (about 2 minutes on one free core) into OUT_DIR (default runs/load_compare) and
prints one markdown table: success, the least ZMP margins (in y, and radial), the peak joint torque
of each arm while the box is held (from lift-off), the worst mass error during the lift and the load CoM error at the end.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from heavylift.config import load_scenario
from heavylift.load_eval import lift_off_index
from heavylift.model import JOINT_NAMES
from heavylift.runlog import load_log
from heavylift.runs import run_to_folder

USED = ["estimator.load_com=true", "estimator.momentum=true", "planner.y_compensation=true",
        "controller.lever_split=true"]
PAPER = ["estimator.load_com=false", "estimator.momentum=false", "planner.y_compensation=false",
         "controller.lever_split=false"]


def arm_peaks(tau: np.ndarray, held: np.ndarray) -> dict[str, tuple[float, str]]:
    """Peak |τ| [N·m] of each arm's joints while the box is held (``held``: ticks), and which joint."""
    out = {}
    for side in ("left", "right"):
        cols = [i for i, name in enumerate(JOINT_NAMES) if name.startswith(side + "_")]
        peak = np.abs(tau[held][:, cols]).max(axis=0)
        j = int(np.argmax(peak))
        out[side] = (float(peak[j]), JOINT_NAMES[cols[j]])
    return out


def main(out: Path) -> None:
    rows = []
    for scenario in ("pickup_offset", "pickup_offset_long", "pickup"):
        for label, sets in (("paper", PAPER), ("estimate used", USED)):
            folder = out / f"{scenario}-{label.replace(' ', '_')}"
            summary, _ = run_to_folder(load_scenario(scenario, sets), folder, plots=False)
            log = load_log(folder / "log.npz")
            config = load_scenario(folder / "config.yaml")
            peaks = arm_peaks(log["tau"].astype(float), np.arange(len(log["t"])) >= lift_off_index(log, config))
            rows.append((scenario, label, summary, peaks))
    print("| scenario | controller | success | least ZMP y margin [m] | least ZMP margin [m] | "
          "peak τ left arm, held [N·m] | peak τ right arm, held [N·m] | mass error, lift max [%] | load CoM error [m] |")
    print("|---|---|---|---|---|---|---|---|---|")
    for scenario, label, s, peaks in rows:
        print(f"| {scenario} | {label} | {s['success']} | {s['zmp_y_margin_min_m']:.3f} | {s['zmp_margin_min_m']:.3f} | "
              f"{peaks['left'][0]:.1f} ({peaks['left'][1]}) | {peaks['right'][0]:.1f} ({peaks['right'][1]}) | "
              f"{s['mass_error_lift_max_pct']:.2f} | {s['load_com_error_m']:.4f} |")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("runs/load_compare"))
