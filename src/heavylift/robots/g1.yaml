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
base: pelvis
locked:   # Unitree's default standing pose [rad]; every other unmapped joint at 0
  left_hip_pitch_joint: -0.1
  left_knee_joint: 0.3
  left_ankle_pitch_joint: -0.2
  right_hip_pitch_joint: -0.1
  right_knee_joint: 0.3
  right_ankle_pitch_joint: -0.2
home:     # elbows bent 1 rad, wrists pitched back as much: the palms face each other, fingers forward
  left_elbow_joint: 1.0
  right_elbow_joint: 1.0
  left_wrist_pitch_joint: -1.0
  right_wrist_pitch_joint: -1.0
torque_limits: {}   # all from the URDF's effort (waist roll/pitch 35, wrists 25/5 N·m)
support:
  kind: plate
  radius: 0.20
