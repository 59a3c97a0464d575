"""What the controller infers from its sensors: the object's mass (eq. 5), its load CoM, the ZMP."""
