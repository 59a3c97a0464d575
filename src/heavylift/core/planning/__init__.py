"""The paper's CoM planners (eqs. 1-4) and the task sequencer's trajectories."""
