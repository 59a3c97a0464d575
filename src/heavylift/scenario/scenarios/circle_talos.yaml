# The paper's Sec. 4.2 circle (circle.yaml) scaled to PAL TALOS (robots/talos.yaml): kist19's
# circle, 0.35-0.85 m up, is far below TALOS's shoulders (1.32 m up).
# The rule: kist19's circle (centre (0.50, +/-0.20, 0.60) m, diameter 0.50 m) scaled about the
# shoulder (each arm's first joint at home, world frame) by the ratio of the palms' reach,
# `heavylift robot check`'s "farthest from the shoulder": TALOS 0.830 m / kist19 0.911 m = 0.911.
# Shoulders: kist19 (0.064, 0.10, 0.876) m, TALOS (0.002, 0.157, 1.323) m. So the circle's centre,
# palms' y and radius are the same fraction of the reach as kist19's (centre 0.57 R from the
# shoulder, radius 0.27 R, far point 0.82 R), rounded to the centimetre; the period, turns and
# ramp are kist19's.
# TALOS stands on its own feet (the mapping's support.kind: feet, one F/T per ankle). A circle does
# not take the profile's `pickup:` (docs/robot-mapping.md "Pick-up defaults"), so what the arms'
# torque limits need is copied from talos.yaml's `pickup:` section: the soles' friction, the
# planner (BPB, u_x = the soles' front edge 0.091 m less margin 0.04; the z planner about the
# standing CoM height), the softer gains (wrists of 3-6.6 N·m) and the QP's settings. Compare with
# `heavylift compare circle --robot talos`.
name: circle_talos
description: >-
  PAL TALOS on its own feet, Sec. 4.2 scaled to its reach: both palms, at y = +/-0.25 m, track a
  circle of diameter 0.46 m centred at x 0.40 m, z 1.07 m, one turn per 6 s, three full turns
  between speed ramps; no object; BPB planner, two ankle F/T sensors summed.
seed: 0
robot:
  spec: talos
plate:
  friction: 1.0
object:
  present: false
planner:
  kind: bpb
  margin: 0.04
  s_x: 0.40
  k_x: 0.08
  u_z: 0.89
  l_z: 0.86
  s_z: 1.00
  k_z: 0.40
  tau: 0.5
controller:
  hand_stiffness: [800, 300, 800, 10, 10, 10]
  hand_damping: [60, 30, 60, 0.5, 0.5, 0.5]
  com_stiffness: [3000, 500, 500]
  com_damping: [300, 80, 80]
  joint_damping: 0.5
  posture_stiffness: 2.0
  qp:
    palm_rot_kp: 4.0
    palm_rot_kd: 4.0
    trunk_posture_factor: 1000
tasks:
  - {phase: settle, hold: 1.0}
  # from the half-sitting pose to the circle's near point (0.40 - 0.23, +/-0.25, 1.07)
  - {phase: approach, left: [0.17, 0.25, 1.07], right: [0.17, -0.25, 1.07], move: 2.0, hold: 0.5}
  - phase: circle
    circle: {x: 0.40, z: 1.07, diameter: 0.46, period: 6.0, turns: 3, y: 0.25, ramp: 3.0}
    hold: 0.5
