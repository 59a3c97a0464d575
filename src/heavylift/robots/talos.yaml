# PAL TALOS (example-robot-data's talos_reduced.urdf, unmodified): torso 2 + arms 2×7 mapped, legs
# locked in the SRDF's half-sitting pose, standing on its own feet with one 6-axis F/T per ankle.
name: talos
description: PAL TALOS, legs locked half-sitting, on its own feet, one F/T sensor per ankle
model:
  package: example-robot-data
  path: robots/talos_data/robots/talos_reduced.urdf
trunk: [torso_1_joint, torso_2_joint]
arms:
  left:  [arm_left_1_joint, arm_left_2_joint, arm_left_3_joint, arm_left_4_joint,
          arm_left_5_joint, arm_left_6_joint, arm_left_7_joint]
  right: [arm_right_1_joint, arm_right_2_joint, arm_right_3_joint, arm_right_4_joint,
          arm_right_5_joint, arm_right_6_joint, arm_right_7_joint]
palms:
  # a flat pad on the inner side of each gripper, just outside its housing (the gripper's motor
  # link reaches 0.101 m from the wrist axis towards the box): a pad inside it would never touch
  left:  {body: arm_left_7_link,  pos: [0.0, -0.108, -0.10], normal: [0, -1, 0], pad: [0.10, 0.08, 0.01]}
  right: {body: arm_right_7_link, pos: [0.0,  0.108, -0.10], normal: [0,  1, 0], pad: [0.10, 0.08, 0.01]}
base: base_link
locked:   # talos.srdf "half_sitting" [rad]
  leg_left_3_joint: -0.411354
  leg_left_4_joint: 0.859395
  leg_left_5_joint: -0.448041
  leg_left_6_joint: -0.001708
  leg_right_3_joint: -0.411354
  leg_right_4_joint: 0.859395
  leg_right_5_joint: -0.448041
  leg_right_6_joint: -0.001708
home:     # talos.srdf "half_sitting"
  torso_2_joint: 0.006761
  arm_left_1_joint: 0.25847
  arm_left_2_joint: 0.173046
  arm_left_3_joint: -0.0002
  arm_left_4_joint: -0.525366
  arm_left_7_joint: 0.1
  arm_right_1_joint: -0.25847
  arm_right_2_joint: -0.173046
  arm_right_3_joint: 0.0002
  arm_right_4_joint: -0.525366
  arm_right_7_joint: 0.1
torque_limits: {}   # all from the URDF's effort
support:
  kind: feet
  soles:   # the foot contact box of TSID's TALOS examples (0.21 x 0.138 m) about the sole frames
    - {body: left_sole_link,  pos: [-0.005, 0, 0], size: [0.21, 0.138]}
    - {body: right_sole_link, pos: [-0.005, 0, 0], size: [0.21, 0.138]}
  ft:
    - {body: leg_left_6_link, pos: [0, 0, 0]}
    - {body: leg_right_6_link, pos: [0, 0, 0]}
