"""Metrics of a run log (summary, friction metrics, consumed torque)."""
