# The paper's Sec. 4.3 pick-up on the Unitree G1 (robots/g1.yaml): waist 3 + arms 2x7 mapped, legs
# locked standing, the robot on a loose 0.20 m plate under its soles with the F/T sensor under
# the pelvis. The box suits G1's reach (shoulders 1.10 m up, 0.47 m from shoulder to palm) and its
# 5 N·m wrist pitch/yaw limits: a 2 kg box hangs 10 N on each palm, 0.10 m ahead of the wrist.
name: pickup_g1
description: >-
  Unitree G1: approach, squeeze and lift a 2 kg box of unknown mass, 0.18 m wide, at x 0.32 m,
  centre height 0.85 m, standing on a 0.20 m-radius loose plate; BPB planner, F/T under the pelvis.
seed: 0
robot:
  spec: g1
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
tasks:
  - {phase: settle, hold: 1.0}
  # palms 5 cm off the box's side faces, then 3 cm past them: the y springs (1000 N/m) squeeze
  # with about 30 N a side, three times the friction the 10 N weight share needs, and load the
  # 5 N·m wrist yaws to 4.2 N·m (with 2.5 cm the box crept out of the palms in pitch during the
  # last lift; with 3.5 cm and 2.5 kg the wrist yaws reached 0.98 of their limit)
  - {phase: approach, frame: object, left: [0.0, 0.14, 0.0], right: [0.0, -0.14, 0.0], move: 3.0, hold: 1.0}
  - {phase: grasp, frame: object, left: [0.0, 0.06, 0.0], right: [0.0, -0.06, 0.0], move: 2.0, hold: 1.5}
  - {phase: lift, raise: 0.06, move: 5.0, hold: 1.0}
  # towards the chest and up; eps of eq. 8 ramps to 1 from here
  - {phase: lift, left: [0.26, 0.06, 1.00], right: [0.26, -0.06, 1.00], move: 5.0, feedforward: true}
  - {phase: hold, hold: 6.0}
