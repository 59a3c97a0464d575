# heavylift's own 19-DOF upper body (SPEC.md, "The robot"): the shipped MJCF, described exactly.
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
  radius: 0.25      # SPEC.md: plate radius 0.25 m by default
