# The paper's Sec. 4.2 circle (circle.yaml) scaled to the Unitree G1 (robots/g1.yaml): kist19's
# circle is out of G1's reach (its far and low points 0.90 m from the shoulder, the arm 0.77 m long).
# The rule: kist19's circle (centre (0.50, +/-0.20, 0.60) m, diameter 0.50 m) scaled about the
# shoulder (each arm's first joint at home, world frame) by the ratio of the palms' reach,
# `heavylift robot check`'s "farthest from the shoulder": G1 0.521 m / kist19 0.911 m = 0.572.
# Shoulders: kist19 (0.064, 0.10, 0.876) m, G1 (0.000, 0.10, 1.096) m. So the circle's centre,
# palms' y and radius are the same fraction of the reach as kist19's (centre 0.57 R from the
# shoulder, radius 0.27 R, far point 0.82 R), rounded to the centimetre; the period, turns and
# ramp are kist19's (the palms move 0.57 times as fast).
# The support is G1's pick-up one (g1.yaml's `pickup:`, docs/robot-mapping.md "Pick-up defaults",
# which a circle does not take): a loose 0.20 m-radius plate under its soles; the planner is the
# profile's (BPB, u_x = 0.20 - margin); the QP's trunk posture factor is the pick-up's. Compare with `heavylift compare circle --robot g1`.
name: circle_g1
description: >-
  Unitree G1, Sec. 4.2 scaled to its reach: both palms, at y = +/-0.16 m, track a circle of
  diameter 0.29 m centred at x 0.25 m, z 0.94 m, one turn per 6 s, three full turns between speed
  ramps; no object; standing on a 0.20 m-radius loose plate; BPB planner, F/T under the pelvis.
seed: 0
robot:
  spec: g1
plate:
  radius: 0.20
object:
  present: false
controller:
  qp:
    # the QP's posture task holds the waist 1000x harder than the arms, as g1.yaml's pick-up
    trunk_posture_factor: 1000
    # the QP's palm orientation task as soft as TALOS's (critically damped, 4 1/s^2): at 400 1/s^2 the
    # full fingers-forward pose over-constrains G1's 7-joint arms on this circle, whose local solution
    # runs the shoulder roll onto its 2.25 rad stop before the far point and then swings the shoulder
    # at 3.6-4.4 rad/s into another branch: the F/T ZMP crossed the plate's edge at 8.2 s (docs/qp.md,
    # "circle g1"); no object is held, eq. 8's own rotational springs let the palms turn 8 deg
    palm_rot_kp: 4.0
    palm_rot_kd: 4.0
tasks:
  - {phase: settle, hold: 1.0}
  # from the home pose to the circle's near point (0.25 - 0.145, +/-0.16, 0.94)
  - {phase: approach, left: [0.105, 0.16, 0.94], right: [0.105, -0.16, 0.94], move: 2.0, hold: 0.5}
  - phase: circle
    circle: {x: 0.25, z: 0.94, diameter: 0.29, period: 6.0, turns: 3, y: 0.16, ramp: 3.0}
    hold: 0.5
