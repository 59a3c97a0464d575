# The paper's Sec. 4.3 simulation (Table 1): pick up a 20 kg box of unknown mass.
# Every key not given here takes the default of heavylift.scenario.schema.SCHEMA.
name: pickup
description: >-
  Table 1: approach, squeeze and lift a 20 kg box of unknown mass, 0.30 m wide, at x 0.60 m,
  centre height 0.20 m, standing on a 0.25 m-radius loose plate; BPB planner, base F/T estimate.
seed: 0
plate:
  radius: 0.25
object:
  mass: 20.0
  size: [0.20, 0.30, 0.20]
  x: 0.60
  z: 0.20
planner:
  kind: bpb
  # u_x (eq. 1's bound) left out: the plate radius less planner.margin (0.02 m), 0.23 m
  s_x: 0.56
  k_x: 0.14
  tau: 0.5
tasks:
  - {phase: settle, hold: 1.0}
  # Table 1 row 1 [cm]: Left(60, 20, 20) Right(60, -20, 20), relative to the box centre
  - {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 3.0, hold: 1.0}
  # row 2: Left(60, -15, 20) Right(60, 15, 20): past the far faces on purpose, the springs squeeze
  - {phase: grasp, frame: object, left: [0.0, -0.15, 0.0], right: [0.0, 0.15, 0.0], move: 2.0, hold: 1.5}
  # straight up first: a diagonal path would drag the box across its support
  # The springs alone take the weight over while the target rises, so the estimate, and with
  # it the CoM reference, grows as slowly as the target moves.
  - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
  # row 3: Left(20, -20, 60) Right(20, 20, 60); eps of eq. 8 ramps to 1 from here
  - {phase: lift, left: [0.20, -0.20, 0.60], right: [0.20, 0.20, 0.60], move: 5.0, feedforward: true}
  - {phase: hold, hold: 6.0}
