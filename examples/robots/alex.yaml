# A worked robot mapping for a robot heavylift does not ship: Boardwalk Robotics' Alex, a dual-arm
# humanoid upper body (spine 3 + arms 2×7 + neck 2 revolute joints, 46.8 kg), from the unmodified
# URDF in the `example-robot-data` package (upstream github.com/boardwalkrobotics/alex-robot-models,
# licence CC-BY-NC-ND-4.0: heavylift reads it from your installation, never copies it).
#
#   pip install 'heavylift[robots]'            # brings example-robot-data
#   heavylift robot check examples/robots/alex.yaml
#   heavylift run examples/robots/pickup_alex.yaml --robot examples/robots/alex.yaml
#
# Schema: docs/robot-mapping.md. Every name below is the URDF's own (`<joint name>`, `<link name>`).

name: alex            # the profile's name in logs and summary.json (one path component)
description: Boardwalk Robotics Alex (nub hands), neck locked, upper body on a loose plate

model:
  # the model is a file inside an installed Python distribution; `path` is matched against the
  # distribution's file list, so it works wherever pip put the package's data
  package: example-robot-data
  path: robots/alex_description/urdf/alex_nub_hands.urdf
  # its meshes are `package://example-robot-data/robots/...` URIs: resolved through the installed
  # distribution of that name, so no `packages:` roots are needed
  # file: ../models/alex.urdf   # the alternative for a URDF/MJCF on disk (relative to this file)

# The paper's joint order in q, q̇ and τ is [left arm, right arm, trunk], each as listed here.
trunk: [SpineYaw, SpineRoll, SpinePitch]       # the waist: what the CoM planners move (eqs. 1–2)
arms:                                          # shoulder to wrist along one chain
  left:  [LeftShoulderPitch, LeftShoulderRoll, LeftShoulderYaw, LeftElbowPitch,
          LeftWristYaw, LeftWristRoll, LeftGripperYaw]
  right: [RightShoulderPitch, RightShoulderRoll, RightShoulderYaw, RightElbowPitch,
          RightWristYaw, RightWristRoll, RightGripperYaw]
# NeckYaw and NeckPitch are in neither list: locked (at 0 unless given under `locked:`).

palms:
  # Alex's "nub" hands are 0.1 m knobs with no flat face, so a flat pad is added on the inner side
  # of each one. `leftNub`/`rightNub` hang from the gripper links on fixed joints; heavylift keeps
  # such links as bodies (MuJoCo's URDF `fusestatic` is turned off), so a palm can name them.
  # pos: pad centre in the nub's frame (the knob spans z = 0 … −0.07 m, radius 0.05 m) [m];
  # normal: outward, towards the box when squeezing (the left palm faces the robot's right);
  # pad: [length, width, thickness] [m].
  left:  {body: leftNub,  pos: [0.0, -0.05, -0.035], normal: [0, -1, 0], pad: [0.08, 0.07, 0.01]}
  right: {body: rightNub, pos: [0.0,  0.05, -0.035], normal: [0,  1, 0], pad: [0.08, 0.07, 0.01]}

base: Pelvis          # the URDF's root link; the F/T sensor sits under it, between it and the plate

locked: {}            # NeckYaw, NeckPitch at 0 [rad] (the SRDF's "default" pose)

home:                 # start pose [rad]; unlisted mapped joints start at 0 (arms hanging down)
  LeftElbowPitch: -1.6    # forearms forward: palms at (0.34, ±0.24, 0.20) m from the base
  RightElbowPitch: -1.6

torque_limits:        # [N·m]; joints not listed take the URDF's `effort`
  # the URDF gives the right shoulder and elbow effort="1000" (placeholders: the left arm's same
  # actuators say 150/150/80/80); the mirror of the left arm is the honest limit
  RightShoulderPitch: 150.0
  RightShoulderRoll: 150.0
  RightShoulderYaw: 80.0
  RightElbowPitch: 80.0

support:
  kind: plate         # the paper's set-up: a loose disk under the base, the F/T sensor between
  radius: 0.25        # [m]; u_x defaults to this front edge less planner.margin

# Known defect of this upstream URDF, harmless here: each nub's <collision> has
# origin xyz="0 1.57 0" (the visual's rpy typed as a position), so a collision knob floats 1.57 m
# beside each hand along the nub's y axis. With the palms squeezing sideways that is far to the
# robot's side, away from the box, the plate and the floor; `heavylift robot check` and the
# build are unaffected (the knob weighs nothing: masses come from the <inertial> tags only).
