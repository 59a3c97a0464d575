# The paper's Sec. 4.2 simulation (Figs. 4 and 5): both palms trace a circle in the sagittal plane.
# Every key not given here takes the default of heavylift.scenario.schema.SCHEMA.
name: circle
description: >-
  Sec. 4.2: both palms, at y = +/-0.20 m, track a circle of diameter 0.5 m centred at x 0.5 m,
  z 0.6 m, one turn per 6 s, three full turns between a minimum-jerk speed ramp up and down;
  no object; the planner's x_obj is the palms' midpoint. Compare planners with
  `heavylift compare circle` (Fig. 5).
seed: 0
object:
  present: false
planner:
  kind: bpb
  # the paper's Fig. 2 bound for its Sec. 4.2 comparison (BPB and BP alike), not the pick-up's
  # plate-radius-less-margin default: no object is held, and Figs. 4-5 are drawn with 0.25 m
  u_x: 0.25
tasks:
  - {phase: settle, hold: 1.0}
  # from the home pose palms (0.30, +/-0.20, 0.45) to the circle's near point (0.25, +/-0.20, 0.60)
  - {phase: approach, left: [0.25, 0.20, 0.60], right: [0.25, -0.20, 0.60], move: 2.0, hold: 0.5}
  # angle speed ramps 0 -> 2*pi/6 rad/s over 3 s (a quarter turn), 3 turns at full speed, ramps down
  - phase: circle
    circle: {x: 0.50, z: 0.60, diameter: 0.50, period: 6.0, turns: 3, y: 0.20, ramp: 3.0}
    hold: 0.5
