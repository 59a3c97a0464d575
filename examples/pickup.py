"""Run the Table 1 pick-up from Python and print what the controller achieved.

    uv run python examples/pickup.py [MASS_KG]
"""

import sys

from heavylift.scenario.load import load_scenario
from heavylift.analysis.metrics import summarize
from heavylift.sim.runner import run_scenario

mass = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0
config = load_scenario("pickup", {"object.mass": mass})
result = run_scenario(config)
summary = summarize(result)
log = result.log.arrays()  # every 1 ms tick: q, tau, palm targets and poses, CoM, ZMP, mass estimate

print(f"lifted {summary['mass_true_kg']:.0f} kg: success={summary['success']}, "
      f"estimate {summary['mass_estimate_kg']:.2f} kg, ZMP peak {summary['zmp_x_peak_m']:.3f} m "
      f"of {summary['support_radius_m']} m, CoM settles at x = {summary['com_x_final_m']:.3f} m")
print(f"{len(log['t'])} ticks logged, {summary['real_time_factor']:.1f}x real time")
