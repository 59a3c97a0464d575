# The paper's robot experiment (Sec. 5, Table 2), simulated: the KUDA test with a 5 kg plate,
# two-finger grippers and joint friction. Every key not given here takes the default of
# heavylift.scenario.schema.SCHEMA.
name: experiment
description: >-
  Table 2: approach, grasp and lift a 5 kg plate (0.49 x 0.20 x 0.02 m) of unknown mass at x 0.60,
  z 0.38, with two-finger grippers, static and kinetic joint friction and the friction compensator;
  BPB planner, base F/T estimate, 0.25 m-radius loose plate.
seed: 0
robot:
  model: robot_gripper
plate:
  radius: 0.25
# The plate lies flat, its 0.49 m along y, on a stand 0.29 m wide (scene.py: 60 % of the plate),
# so its ends overhang by 0.10 m: the grippers, fingers forward, take it by the ends, one jaw
# above and one below its 0.02 m thickness.
object:
  mass: 5.0
  size: [0.20, 0.49, 0.02]
  x: 0.60
  z: 0.38
  friction: 0.6
planner:
  kind: bpb
  tau: 0.5
friction:
  enabled: true
friction_compensation:
  enabled: true
success:
  min_lift_m: 0.20     # the Table 2 lift raises the plate 0.27 m (0.38 -> 0.65)
tasks:
  - {phase: settle, hold: 1.5, grip: open}
  # out to the side first: a straight line from the job pose would run the lower jaw into the
  # plate's near corner
  - {phase: approach, left: [0.42, 0.33, 0.42], right: [0.42, -0.33, 0.42], move: 2.0}
  # Table 2 row 1 [cm]: Left(60, 32, 38) Right(60, -32, 38), the open jaws beside the plate's ends
  - {phase: approach, left: [0.60, 0.32, 0.38], right: [0.60, -0.32, 0.38], move: 2.5, hold: 0.5}
  # row 2: Left(60, 25, 38) Right(60, -25, 38): the ends slide 0.025 m into the open jaws
  - {phase: grasp, left: [0.60, 0.25, 0.38], right: [0.60, -0.25, 0.38], move: 2.0, hold: 0.5}
  - {phase: grasp, grip: close, hold: 1.5}
  # off the stand straight up first; the springs take the weight as the target rises
  - {phase: lift, raise: 0.04, move: 2.0, hold: 0.5}
  # row 3: Left(32, 25, 65) Right(32, -25, 65); eps of eq. 8 ramps to 1 from here
  - {phase: lift, left: [0.32, 0.25, 0.65], right: [0.32, -0.25, 0.65], move: 5.0, feedforward: true}
  - {phase: hold, hold: 5.0}
