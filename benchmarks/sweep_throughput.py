"""Sweep throughput: closed-loop runs per minute with 1 and with 2 local worker processes.

    uv run python benchmarks/sweep_throughput.py [--runs-per-worker 3] [--scenario pickup] [--out FILE.json]

See heavylift.studies.throughput; ``heavylift bench --sweep`` reports it beside the loop benchmark.
"""

import sys

from heavylift.studies.throughput import main

if __name__ == "__main__":
    sys.exit(main())
