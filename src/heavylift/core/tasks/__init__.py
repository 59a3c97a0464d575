"""The tasks both controllers drive: palm or forearm frames, the CoM, the posture."""
