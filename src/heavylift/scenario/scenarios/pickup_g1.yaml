# The paper's Sec. 4.3 pick-up on the Unitree G1 (robots/g1.yaml): waist 3 + arms 2x7 mapped, legs
# locked standing, the robot on a loose 0.20 m plate under its soles with the F/T sensor under
# the pelvis. The box, the plate and the task list are the profile's pick-up defaults (g1.yaml's
# `pickup:` section, docs/robot-mapping.md "Pick-up defaults"): this is `heavylift run pickup
# --robot g1` under its own name.
name: pickup_g1
description: >-
  Unitree G1: approach, squeeze and lift a 2 kg box of unknown mass, 0.18 m wide, at x 0.32 m,
  centre height 0.85 m, standing on a 0.20 m-radius loose plate; BPB planner, F/T under the pelvis.
seed: 0
robot:
  spec: g1
