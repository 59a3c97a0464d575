"""The 1 kHz loop against bare physics (issue: performance).

    uv run python benchmarks/loop.py [--out FILE.json]      (same as: uv run heavylift bench)

Prints and writes JSON with the median and p99 [µs] of the bare mj_step, the controller tick and
the closed-loop tick with logging, their ratio, the controller's share of the 1 ms period and the
real-time factor of a whole pick-up run.
"""

import sys

from heavylift.cli.main import main

if __name__ == "__main__":
    sys.exit(main(["bench", *sys.argv[1:]]))
