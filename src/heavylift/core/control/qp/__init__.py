"""The constrained whole-body QP: its problem, compiled assembly, workspace and solver."""
