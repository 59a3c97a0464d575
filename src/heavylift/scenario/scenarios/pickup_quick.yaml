# Table 1 done as one quick lift (the regime of the paper's smoothing argument, Sec. 3.2).
# Every key not given here takes the default of heavylift.scenario.schema.SCHEMA.
name: pickup_quick
description: >-
  Table 1 with a quick lift: the weight estimate is fed forward through the palms from the
  start of the lift and the box comes up in 1 s, so the estimate, and the CoM reference of
  eq. 4, change like a step: the regime in which the paper's smoothing (eq. 6) matters.
  An 8 kg box and a 5 cm planner margin: the weight comes on faster than the CoM can move, so
  the ZMP first goes where the unmoved CoM and the new load put it together.
seed: 0
plate:
  radius: 0.25
object:
  # The ZMP peaks where the robot's unmoved CoM and the box's weight at x 0.60 put it together:
  # the feed-forward (eps of eq. 8 = 1) closes a loop through the support, every newton fed
  # forward unloads it and the base F/T reads it as load, so the estimate runs from 10 % to 90 %
  # in 0.17-0.31 s whether the raise takes 1 s or 3 s (or eps ramps over 0.1 s or 1 s), while
  # the CoM has moved 3-7 mm. With 12 kg and u_x 0.23 m that peak is 0.268 m, past the 0.25 m
  # edge (least margin -17.6 mm raw; the watch aborts); a slower raise or ramp alone leaves it
  # past the edge (-7 to -13 mm), and so does a planner margin alone up to 0.07 m.
  mass: 8.0
  size: [0.20, 0.30, 0.20]
  x: 0.60
  z: 0.20
controller:
  feedforward_ramp_s: 0.1
planner:
  kind: bpb
  # u_x left out: the plate radius less planner.margin, 0.20 m: the CoM waits for the box
  # 2 cm further back than with the default margin (0.64 u_x at x_obj 0.60, eq. 1)
  margin: 0.05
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
  # eps of eq. 8 jumps to 1 (within 0.1 s) as the lift starts: the estimate closes a fast loop
  - {phase: lift, raise: 0.08, move: 1.0, hold: 1.0, feedforward: true}
  # row 3: Left(20, -20, 60) Right(20, 20, 60)
  - {phase: lift, left: [0.20, -0.20, 0.60], right: [0.20, 0.20, 0.60], move: 5.0}
  - {phase: hold, hold: 6.0}
