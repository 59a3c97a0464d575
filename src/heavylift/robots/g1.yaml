# Unitree G1 29-DOF (example-robot-data's g1_29dof_rev_1_0.urdf, unmodified): waist 3 + arms 2×7
# mapped, legs locked in Unitree's default standing pose, the robot on a loose plate like the paper's.
name: g1
description: Unitree G1 29-DOF, legs locked standing, upper body on a loose plate
model:
  package: example-robot-data
  path: robots/g1_description/urdf/g1_29dof_rev_1_0.urdf
trunk: [waist_yaw_joint, waist_roll_joint, waist_pitch_joint]
arms:
  left:  [left_shoulder_pitch_joint, left_shoulder_roll_joint, left_shoulder_yaw_joint,
          left_elbow_joint, left_wrist_roll_joint, left_wrist_pitch_joint, left_wrist_yaw_joint]
  right: [right_shoulder_pitch_joint, right_shoulder_roll_joint, right_shoulder_yaw_joint,
          right_elbow_joint, right_wrist_roll_joint, right_wrist_pitch_joint, right_wrist_yaw_joint]
palms:
  left:  {body: left_wrist_yaw_link,  pos: [0.10, -0.05, 0.0], normal: [0, -1, 0], pad: [0.08, 0.06, 0.01]}
  right: {body: right_wrist_yaw_link, pos: [0.10, 0.05, 0.0], normal: [0,  1, 0], pad: [0.08, 0.06, 0.01]}
# forearm pads for a forearm hold (a scenario's grasp.hold: forearms, docs/grasp.md): on the elbow
# links (the forearm between the elbow and the 25 N·m wrist roll), 9 cm along the forearm from the
# elbow axis (the mesh ends at 12 cm), on the inner face of the link's collision mesh, facing the box
forearms:
  left:  {body: left_elbow_link,  pos: [0.09, -0.035, -0.01], normal: [0, -1, 0], pad: [0.08, 0.05, 0.01]}
  right: {body: right_elbow_link, pos: [0.09,  0.035, -0.01], normal: [0,  1, 0], pad: [0.08, 0.05, 0.01]}
base: pelvis
# the legs, hip to ankle: locked at their home values (Unitree's default standing pose) unless a
# build maps them (active legs, docs/robot-mapping.md); every other unmapped joint is locked at 0
legs:
  left:  [left_hip_pitch_joint, left_hip_roll_joint, left_hip_yaw_joint, left_knee_joint,
          left_ankle_pitch_joint, left_ankle_roll_joint]
  right: [right_hip_pitch_joint, right_hip_roll_joint, right_hip_yaw_joint, right_knee_joint,
          right_ankle_pitch_joint, right_ankle_roll_joint]
home:     # the legs in Unitree's default standing pose [rad]; elbows bent 1 rad, wrists pitched
          # back as much: the palms face each other, fingers forward
  left_hip_pitch_joint: -0.1
  left_knee_joint: 0.3
  left_ankle_pitch_joint: -0.2
  right_hip_pitch_joint: -0.1
  right_knee_joint: 0.3
  right_ankle_pitch_joint: -0.2
  left_elbow_joint: 1.0
  right_elbow_joint: 1.0
  left_wrist_pitch_joint: -1.0
  right_wrist_pitch_joint: -1.0
torque_limits: {}   # all from the URDF's effort (waist roll/pitch 35, wrists 25/5 N·m)
support:
  kind: plate
  radius: 0.20
# The pick-up that suits G1 (docs/robot-mapping.md, "Pick-up defaults"): what `heavylift run pickup
# --robot g1` and pickup_g1 use. The box suits G1's reach (shoulders 1.10 m up, 0.47 m from shoulder
# to palm) and its 5 N·m wrist pitch/yaw limits: a 2 kg box hangs 10 N on each palm, 0.10 m ahead
# of the wrist. Every target is in the box's frame (frame: object, from its centre): --set object.x
# or object.z moves the whole task with the box.
pickup:
  plate:
    radius: 0.20
  object:
    mass: 2.0
    size: [0.16, 0.18, 0.16]
    x: 0.32
    z: 0.85
  planner:
    kind: bpb
    s_x: 0.56
    k_x: 0.14
    tau: 0.5
  controller:
    qp:
      # the QP (controller.kind: qp) squeezes with its palm spring beyond a dead band (1 cm by
      # default), 10 N less than eq. 8's 30 N here: the box crept out in pitch (as eq. 8's with a
      # 2.5 cm squeeze, below); 3 mm gives 27 N (docs/qp.md)
      squeeze_deadband: 0.003
      # the QP's posture task holds the waist 1000x harder than the arms (weight 1, as the palms'):
      # with every joint alike the palm tasks took the cheap waist pitch, which sat on its -0.52 rad
      # stop from 16 s, the roll then ran to +0.52 and the box ended 60 mm off (docs/qp.md, G1)
      trunk_posture_factor: 1000
      # the QP's effort term w_e * sum (tau_j / tau_max_j)^2: at 2 kg no command reaches a limit; 10
      # spends 1 % less torque (mean tau^2 342 against 345 N^2m^2), margin and slip as before (docs/qp.md,
      # "Torque effort and CoM weight")
      effort_weight: 10
  tasks:
    - {phase: settle, hold: 1.0}
    # palms 5 cm off the box's side faces, then 3 cm past them: the y springs (1000 N/m) squeeze
    # with about 30 N a side, three times the friction the 10 N weight share needs, and load the
    # 5 N·m wrist yaws to 4.2 N·m (with 2.5 cm the box crept out of the palms in pitch during the
    # last lift; with 3.5 cm and 2.5 kg the wrist yaws reached 0.98 of their limit)
    - {phase: approach, frame: object, left: [0.0, 0.14, 0.0], right: [0.0, -0.14, 0.0], move: 3.0, hold: 1.0}
    - {phase: grasp, frame: object, left: [0.0, 0.06, 0.0], right: [0.0, -0.06, 0.0], move: 2.0, hold: 1.5}
    - {phase: lift, raise: 0.06, move: 5.0, hold: 1.0}
    # towards the chest and up, 6 cm nearer and 15 cm higher than the box stood (at the default
    # box: (0.26, ±0.06, 1.00) m); eps of eq. 8 ramps to 1 from here
    - {phase: lift, frame: object, left: [-0.06, 0.06, 0.15], right: [-0.06, -0.06, 0.15], move: 5.0,
       feedforward: true}
    - {phase: hold, hold: 6.0}
