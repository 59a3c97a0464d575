"""Studies of many runs: job executor, sweep, chart, tune, fault matrix, benchmark, run folders."""
