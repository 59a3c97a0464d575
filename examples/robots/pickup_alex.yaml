# The Table 1 pick-up (the shipped `pickup` scenario) fitted to Boardwalk Robotics' Alex
# (alex.yaml beside this file): run it with the robot swapped in,
#
#   uv run heavylift run examples/robots/pickup_alex.yaml --robot examples/robots/alex.yaml
#
# What changes from `pickup`, and why (each found by a run that failed without it):
# - planner bounds: what `heavylift robot check examples/robots/alex.yaml` suggests;
# - a 2 kg box, not 20 kg: Alex's wrists have 20 N·m (kist19's several times more);
# - the palms' y springs 300 N/m, not 1000: squeezing 0.15 m past each face at 1000 N/m held
#   Alex's 80 N·m shoulder yaws at their limit and tripped the joint-velocity screen (5 rad/s)
#   during the grasp;
# - the lift ends at (0.40, ±0.20, 0.45) m, not (0.20, ±0.20, 0.60): brought to the chest the
#   box slid 7 cm sideways and ended 0.096 m from its target (with the safety layer on, an F/T
#   step fault at 18.3 s ended it first).
name: pickup_alex
description: >-
  Table 1's place for Alex: approach, squeeze and lift a 2 kg box of unknown mass, 0.30 m wide,
  at x 0.60 m, centre height 0.20 m, on the 0.25 m plate; BPB planner, base F/T estimate.
seed: 0
plate:
  radius: 0.25
object:
  mass: 2.0
  size: [0.20, 0.30, 0.20]
  x: 0.60
  z: 0.20
planner:
  kind: bpb
  u_x: 0.230
  l_z: 0.275
  u_z: 0.356
  s_x: 0.56
  k_x: 0.14
  tau: 0.5
controller:
  hand_stiffness: [3000, 300, 3000, 150, 150, 150]
tasks:
  - {phase: settle, hold: 1.0}
  - {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 3.0, hold: 1.0}
  - {phase: grasp, frame: object, left: [0.0, -0.15, 0.0], right: [0.0, 0.15, 0.0], move: 2.0, hold: 1.5}
  - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
  - {phase: lift, left: [0.40, -0.20, 0.45], right: [0.40, 0.20, 0.45], move: 5.0, feedforward: true}
  - {phase: hold, hold: 6.0}
