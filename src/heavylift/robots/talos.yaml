# PAL TALOS (example-robot-data's talos_reduced.urdf, unmodified): torso 2 + arms 2×7 mapped, legs
# (legs:) locked in the SRDF's half-sitting pose, standing on its own feet with one 6-axis F/T per ankle.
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
# forearm pads for a forearm hold (a scenario's grasp.hold: forearms, docs/grasp.md): on the elbow
# links (arm_*_4_link, the link the elbow joint moves; the forearm shell past it, arm_*_5_link,
# turns on the 3 N·m wrist roll and would hang the load on it), 10 cm down the forearm from the
# elbow axis, at the far end of the link's collision mesh (a pad nearer the elbow lifts little:
# the elbow's torque then goes into pitching the pad against the box, not into raising it), on
# its inner face (7.2 cm from its axis), facing the box
forearms:
  left:  {body: arm_left_4_link,  pos: [-0.009, -0.075, -0.10], normal: [0, -1, 0], pad: [0.08, 0.04, 0.01]}
  right: {body: arm_right_4_link, pos: [-0.009,  0.075, -0.10], normal: [0,  1, 0], pad: [0.08, 0.04, 0.01]}
base: base_link
# the legs, hip to ankle (hip yaw, roll, pitch, knee, ankle pitch, roll): locked at their home
# values (half-sitting) unless a build maps them (active legs, docs/robot-mapping.md)
legs:
  left:  [leg_left_1_joint, leg_left_2_joint, leg_left_3_joint, leg_left_4_joint, leg_left_5_joint,
          leg_left_6_joint]
  right: [leg_right_1_joint, leg_right_2_joint, leg_right_3_joint, leg_right_4_joint, leg_right_5_joint,
          leg_right_6_joint]
home:     # talos.srdf "half_sitting" [rad]
  leg_left_3_joint: -0.411354
  leg_left_4_joint: 0.859395
  leg_left_5_joint: -0.448041
  leg_left_6_joint: -0.001708
  leg_right_3_joint: -0.411354
  leg_right_4_joint: 0.859395
  leg_right_5_joint: -0.448041
  leg_right_6_joint: -0.001708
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
# The pick-up that suits TALOS (docs/robot-mapping.md, "Pick-up defaults"): what `heavylift run
# pickup --robot talos` and pickup_talos use. Elbows of 17.86 N·m and wrists of 3-6.6 N·m (the
# URDF's efforts) carry a 2 kg box held 0.33 m ahead of the base, at chest height (centre 1.00 m
# up). Every target is in the box's frame (frame: object): --set object.x moves the whole task.
pickup:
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
    # the arms' torque limits are a tenth of kist19's: softer palm springs, far softer
    # rotational ones (a wrist joint has 3 N·m)
    hand_stiffness: [800, 300, 800, 10, 10, 10]
    hand_damping: [60, 30, 60, 0.5, 0.5, 0.5]
    com_stiffness: [3000, 500, 500]
    com_damping: [300, 80, 80]
    joint_damping: 0.5
    posture_stiffness: 2.0
    qp:
      # the QP (controller.kind: qp) tracks the palms' orientation by acceleration; its default gain
      # (400 1/s²) asked 360 rad/s² of the 0.9 rad between the half-sitting palms and the targets'
      # fingers-forward frame, unreachable within the arm ranges (6 joints pinned at their limits,
      # palms still 0.3 rad and 75-90 mm off at the end of the approach, the box 5.8 cm short):
      # as soft as eq. 8's 10 N·m/rad here, critically damped (docs/qp.md)
      palm_rot_kp: 4.0
      palm_rot_kd: 4.0
      # the QP's posture task holds the torso 1000x harder than the arms (weight 1, as the palms'):
      # least F/T margin 10 -> 68 mm on Table 1 (59 on the quick lift), CoM x error while reaching
      # 11.9 -> 2.8 mm, mean tau^2 6 % lower; the box 3 mm farther from its target (docs/qp.md)
      trunk_posture_factor: 1000
      # the QP's effort term w_e * sum (tau_j / tau_max_j)^2: 2 spends 3 % less torque (mean tau^2 1635
      # against 1686 N^2m^2), margin as before; 10 loosened the palms' squeeze and lost the box (slip
      # 88 mm): the 3-6.6 N·m wrists have little to spare (docs/qp.md, "Torque effort and CoM weight")
      effort_weight: 2
  tasks:
    - {phase: settle, hold: 1.0}
    # palms 7 cm off the side faces, then 10 cm past them: the y springs (300 N/m) squeeze with
    # about 30 N a side, 1.5 times what friction needs to carry the 2 kg box
    - {phase: approach, frame: object, left: [0.0, 0.22, 0.0], right: [0.0, -0.22, 0.0], move: 3.0, hold: 1.0}
    - {phase: grasp, frame: object, left: [0.0, 0.05, 0.0], right: [0.0, -0.05, 0.0], move: 2.0, hold: 1.5}
    # straight up first, slowly: the springs take the weight over as the target rises
    - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
    # towards the chest and a little higher: 4 cm nearer and 12 cm higher than the box stood (at
    # the default box (0.29, ±0.05, 1.12) m; x is written as 0.29 - 0.33 rounds in binary floating
    # point, so the default run is bit for bit the world-frame one); eps of eq. 8 ramps to 1 here
    - {phase: lift, frame: object, left: [-0.040000000000000036, 0.05, 0.12],
       right: [-0.040000000000000036, -0.05, 0.12], move: 5.0, feedforward: true}
    - {phase: hold, hold: 5.0}
