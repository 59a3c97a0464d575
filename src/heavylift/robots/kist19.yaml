# heavylift's own 19-DOF upper body (docs/design.md, "The robot"): the shipped MJCF, described exactly.
name: kist19
description: heavylift's 19-DOF dual-arm upper body (KIST-like), flat palms, on a loose plate
model:
  file: robot.xml
trunk: [waist_yaw, waist_pitch, chest_pitch]
arms:
  left:  [left_shoulder_girdle, left_shoulder_pitch, left_shoulder_roll, left_shoulder_yaw,
          left_elbow, left_wrist_yaw, left_wrist_pitch, left_wrist_roll]
  right: [right_shoulder_girdle, right_shoulder_pitch, right_shoulder_roll, right_shoulder_yaw,
          right_elbow, right_wrist_yaw, right_wrist_pitch, right_wrist_roll]
palms:   # the model has flat pads (left_palm_pad, right_palm_pad): no pad added; pos = its sites'
  left:  {body: left_palm,  pos: [0.0, -0.012, -0.070], normal: [0, -1, 0]}
  right: {body: right_palm, pos: [0.0,  0.012, -0.070], normal: [0,  1, 0]}
# forearm pads for a forearm hold (grasp.hold: forearms, docs/grasp.md): on the inner side of each
# forearm capsule (radius 0.035 m), 0.10 m down from the elbow, facing the box
forearms:
  left:  {body: left_forearm,  pos: [0.0, -0.035, -0.10], normal: [0, -1, 0], pad: [0.06, 0.12, 0.01]}
  right: {body: right_forearm, pos: [0.0,  0.035, -0.10], normal: [0,  1, 0], pad: [0.06, 0.12, 0.01]}
base: base
# the MJCF's "home" keyframe (palms at (0.30, ±0.20, 0.45) m above the floor)
home:
  waist_yaw: 0.0
  waist_pitch: 0.0487
  chest_pitch: 0.1008
  left_shoulder_girdle: 0.1687
  left_shoulder_pitch: 0.0806
  left_shoulder_roll: 0.2910
  left_shoulder_yaw: -0.5865
  left_elbow: -1.6386
  left_wrist_yaw: 0.1338
  left_wrist_pitch: -0.2967
  left_wrist_roll: 0.4344
  right_shoulder_girdle: -0.1687
  right_shoulder_pitch: 0.0806
  right_shoulder_roll: -0.2910
  right_shoulder_yaw: 0.5865
  right_elbow: -1.6386
  right_wrist_yaw: -0.1338
  right_wrist_pitch: -0.2967
  right_wrist_roll: -0.4344
torque_limits: {}   # all from the MJCF's motor ctrlrange
support:
  kind: plate
  radius: 0.25      # docs/design.md, "The support": 0.25 m by default
# The paper's pick-up (Table 1, docs/robot-mapping.md "Pick-up defaults"): what a pick-up scenario
# written for another robot uses when run with --robot kist19 (pickup.yaml itself gives all of it).
# The targets are Table 1's, in the box's frame: row 3's (0.20, ∓0.20, 0.60) m less the box centre
# (0.60, 0, 0.20) m, written as binary floating point rounds 0.2 - 0.6 and 0.6 - 0.2, so the
# default box gives Table 1's numbers bit for bit.
pickup:
  plate:
    radius: 0.25
  object:
    mass: 20.0
    size: [0.20, 0.30, 0.20]
    x: 0.60
    z: 0.20
  planner:
    kind: bpb
    s_x: 0.56
    k_x: 0.14
    tau: 0.5
  controller:
    qp:
      # the QP's torque terms (controller.kind: qp; docs/qp.md, "Torque effort and CoM weight"): w_tau
      # * |tau|^2 lets the arms move in their null space to a pose that carries the squeeze with less
      # torque (mean tau^2 on Table 1 97 k -> 67 k N^2m^2); the effort w_e * sum (tau_j/tau_max_j)^2
      # keeps the 120 N·m shoulder yaws off their limits (at a limit on 11 % of the ticks without it;
      # on Table 1 with the CoM weight 10: 10.3 % with 35, 9.9 % with 45, 3.4 % with 60, which spends
      # 67.6 k N^2m^2 against 66.4 k)
      torque_weight: 2.0e-3
      effort_weight: 45
      # the torque terms give on the trunk's lean first: the CoM weight raised with them (CoM x error
      # while reaching 13 mm with w_tau alone, 2.0 mm with 10, 1.35 mm with 20, 1.0 mm with 150; with 20
      # the quick lift's measured ZMP peaks at 0.232 m of the 0.25 m plate, watch off, as with 10, but
      # from 30 up it ran 0.27-0.29 m out, past the plate), the
      # palms' weight and gains against the null-space motion (palm error while reaching 3.4-3.7 mm
      # with the default 400 1/s^2, whatever the weight)
      com_weight: [20, 20, 0.05]
      palm_weight: 5
      palm_kp: 500
      palm_kd: 45
  tasks:
    - {phase: settle, hold: 1.0}
    # Table 1 row 1 [cm]: Left(60, 20, 20) Right(60, -20, 20), relative to the box centre
    - {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 3.0, hold: 1.0}
    # row 2: Left(60, -15, 20) Right(60, 15, 20): past the far faces on purpose, the springs squeeze
    - {phase: grasp, frame: object, left: [0.0, -0.15, 0.0], right: [0.0, 0.15, 0.0], move: 2.0, hold: 1.5}
    # straight up first: a diagonal path would drag the box across its support
    - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
    # row 3: Left(20, -20, 60) Right(20, 20, 60); eps of eq. 8 ramps to 1 from here
    - {phase: lift, frame: object, left: [-0.39999999999999997, -0.20, 0.39999999999999997],
       right: [-0.39999999999999997, 0.20, 0.39999999999999997], move: 5.0, feedforward: true}
    - {phase: hold, hold: 6.0}
