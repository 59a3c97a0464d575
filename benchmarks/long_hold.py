"""The 10-minute hold: lift the Table 1 box, hold it for 600 s, and report the mass estimate's drift.

    uv run python benchmarks/long_hold.py [HOLD_S]

About 3.5 minutes of CPU on one core; the README's "Safety and faults" section quotes its numbers.
"""

import dataclasses
import sys

import numpy as np

from heavylift.scenario.load import load_scenario
from heavylift.analysis.metrics import summarize
from heavylift.sim.runner import run_scenario

hold_s = float(sys.argv[1]) if len(sys.argv) > 1 else 600.0
config = load_scenario("pickup")
# the Table 1 hold, made long
config = config.with_changes(tasks=[*config.tasks[:-1], dataclasses.replace(config.tasks[-1], hold=hold_s)])
result = run_scenario(config)
summary = summarize(result)
log = result.log.arrays()
t, m = log["t"], log["mass_estimate"].astype(float)
hold = t >= t[-1] - hold_s + 1.0  # from 1 s into the hold, when the lift's transient has passed
drift = float(np.max(np.abs(m[hold] - m[hold][0])))
same = np.all(np.diff(log["ft"], axis=0) == 0, axis=1)  # ticks whose F/T reading repeated the last one
longest, run = 0, 0
for repeat in same:
    run = run + 1 if repeat else 0
    longest = max(longest, run)
print(f"simulated {t[-1]:.1f} s in {summary['wall_time_s']:.0f} s of wall time "
      f"({summary['real_time_factor']:.1f}x real time)")
print(f"mass estimate: {m[hold][0]:.3f} kg 1 s into the hold, {m[-1]:.3f} kg at the end, "
      f"largest drift {drift:.4f} kg (limit 0.2 kg)")
print(f"faults: {summary['faults'] or 'none'}; success {summary['success']}; held at the end {summary['held_at_end']}")
print(f"max plate tilt {summary['max_plate_tilt_deg']:.3f} deg; longest run of identical F/T readings {longest} ticks "
      f"(stuck needs {config['safety']['ft']['stuck_ticks']})")
