"""Files: run log, atomic writes, output-location checks, bounded YAML reader, results tables."""
