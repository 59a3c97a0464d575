# A short pick-up for the render and report tests: Table 1's approach, squeeze and a quick lift
# of a 12 kg box, in under 12 s of simulated time. (The 1 s raise with the weight fed forward at
# once, as pickup_quick.yaml does it, would take the measured ZMP of a 12 kg box past the plate's
# edge: the balance guard aborts it. Here the springs take the weight first, as in pickup.yaml.)
name: short_lift
description: Table 1 in under 12 s, a 12 kg box lifted quickly (render and report tests).
seed: 0
object:
  mass: 12.0
  size: [0.20, 0.30, 0.20]
  x: 0.60
  z: 0.20
estimator:
  tare_s: 0.4
controller:
  feedforward_ramp_s: 0.1
tasks:
  - {phase: settle, hold: 0.5}
  - {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 2.0, hold: 0.3}
  - {phase: grasp, frame: object, left: [0.0, -0.15, 0.0], right: [0.0, 0.15, 0.0], move: 1.5, hold: 0.8}
  - {phase: lift, raise: 0.08, move: 3.0, hold: 0.4}
  - {phase: lift, left: [0.20, -0.20, 0.60], right: [0.20, 0.20, 0.60], move: 2.5, feedforward: true}
  - {phase: hold, hold: 0.5}
