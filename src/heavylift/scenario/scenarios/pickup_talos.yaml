# The paper's Sec. 4.3 pick-up on PAL TALOS (robots/talos.yaml): torso 2 + arms 2x7 mapped, legs
# locked half-sitting, standing on its own soles (support.kind: feet) with one 6-axis F/T sensor per
# ankle, summed at the base for the mass estimate and the ZMP (heavylift.core.wrench_sum). The
# support region is the soles' convex hull: x from -0.119 to +0.091 m, so u_x = 0.091 - margin.
# The box suits TALOS's arms: elbows of 17.86 N·m and wrists of 3-6.6 N·m (the URDF's efforts)
# carry a 2 kg box held 0.33 m ahead of the base, at chest height (centre 1.00 m up).
name: pickup_talos
description: >-
  PAL TALOS on its own feet: approach, squeeze and lift a 2 kg box of unknown mass, 0.30 m wide,
  at x 0.33 m, centre height 1.00 m; BPB planner, two ankle F/T sensors summed.
seed: 0
robot:
  spec: talos
plate:
  friction: 1.0          # on feet: the soles' friction on the floor (no plate)
object:
  mass: 2.0
  size: [0.16, 0.30, 0.16]
  x: 0.33
  z: 1.00
  friction: 0.8
planner:
  kind: bpb
  # u_x (eq. 1's bound) left out: the soles' front edge (0.091 m) less planner.margin
  margin: 0.04
  s_x: 0.40
  k_x: 0.08
  # the total CoM stays at its standing height (0.88 m); the trunk's 2 joints barely move it
  u_z: 0.89
  l_z: 0.86
  s_z: 1.00
  k_z: 0.40
  tau: 0.5
controller:
  # the arms' torque limits are a tenth of the shipped robot's: softer palm springs, far softer
  # rotational ones (a wrist joint has 3 N·m)
  hand_stiffness: [800, 300, 800, 10, 10, 10]
  hand_damping: [60, 30, 60, 0.5, 0.5, 0.5]
  com_stiffness: [3000, 500, 500]
  com_damping: [300, 80, 80]
  joint_damping: 0.5
  posture_stiffness: 2.0
tasks:
  - {phase: settle, hold: 1.0}
  # palms 7 cm off the side faces, then 10 cm past them: the y springs (300 N/m) squeeze with
  # about 30 N a side, 1.5 times what friction needs to carry the 2 kg box
  - {phase: approach, frame: object, left: [0.0, 0.22, 0.0], right: [0.0, -0.22, 0.0], move: 3.0, hold: 1.0}
  - {phase: grasp, frame: object, left: [0.0, 0.05, 0.0], right: [0.0, -0.05, 0.0], move: 2.0, hold: 1.5}
  # straight up first, slowly: the springs take the weight over as the target rises
  - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
  # towards the chest and a little higher; eps of eq. 8 ramps to 1 from here
  - {phase: lift, left: [0.29, 0.05, 1.12], right: [0.29, -0.05, 1.12], move: 5.0,
     feedforward: true}
  - {phase: hold, hold: 5.0}
