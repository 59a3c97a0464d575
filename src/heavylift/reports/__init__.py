"""Plots and reports drawn from planner curves and run logs."""
