"""One load-chart probe as an ordinary run, to look at a cell's failure in its run folder.

    uv run python benchmarks/chart_probe.py jt|qp X Z MASS [--planner bpb] [--radius 0.25] [--out DIR]

The probe is what ``heavylift chart`` runs for the cell (planner, plate radius, box centre x and z
[m], controller) at box mass MASS [kg] (``heavylift.studies.chart.probe_overrides``: Table 1's
task list moved to the box, the safety layer off), done by ``heavylift run pickup --set ...``, so
the folder has the run's log, summary and figures.
"""
import argparse
import subprocess
import sys

from heavylift.studies.chart import ChartCell, probe_overrides
from heavylift.studies.sweep_spec import yaml_text


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("controller", choices=("jt", "qp"))
    p.add_argument("x", type=float)
    p.add_argument("z", type=float)
    p.add_argument("mass", type=float)
    p.add_argument("--planner", default="bpb")
    p.add_argument("--radius", type=float, default=0.25)
    p.add_argument("--out", default=None)
    args = p.parse_args()
    cell = ChartCell(args.planner, args.radius, args.x, args.z, args.controller)
    out = args.out or f"runs/chart-probe-{args.planner}-{args.controller}-x{args.x}-z{args.z}-{args.mass}kg"
    cmd = ["heavylift", "run", "pickup", "--out", out]
    for key, value in probe_overrides(cell, args.mass).items():  # a command line for another process
        cmd += ["--set", f"{key}={yaml_text(value)}"]
    sys.exit(subprocess.run(cmd).returncode)


if __name__ == "__main__":
    main()
