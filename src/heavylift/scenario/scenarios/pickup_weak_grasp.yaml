# Table 1 with a grasp too weak for the box: the safety layer's slip abort (heavylift.core.safety).
# Every key not given here takes the default of heavylift.scenario.schema.SCHEMA.
name: pickup_weak_grasp
description: >-
  Table 1, but the squeeze targets lie only 8 cm past the box faces instead of 30 cm: the palms'
  grip carries about 15 kg of the 20 kg box, so they slide up its faces while it stays on its
  support, until the lift's inward move tightens the grip and the estimate jumps. The slip
  detector sees the held mass estimate change and aborts: the box is set back down and
  released, the robot retreats, the run fails with the reason.
seed: 0
plate:
  radius: 0.25
object:
  mass: 20.0
  size: [0.20, 0.30, 0.20]
  x: 0.60
  z: 0.20
planner:
  kind: bpb
tasks:
  - {phase: settle, hold: 1.0}
  - {phase: approach, frame: object, left: [0.0, 0.20, 0.0], right: [0.0, -0.20, 0.0], move: 3.0, hold: 1.0}
  # the only change from pickup.yaml: Left(60, 7, 20) Right(60, -7, 20) [cm], 8 cm past each face
  - {phase: grasp, frame: object, left: [0.0, 0.07, 0.0], right: [0.0, -0.07, 0.0], move: 2.0, hold: 1.5}
  - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
  - {phase: lift, left: [0.20, -0.20, 0.60], right: [0.20, 0.20, 0.60], move: 5.0, feedforward: true}
  - {phase: hold, hold: 6.0}
safety:
  # this scenario shows the slip detector: "can I lift it?" would set the box down first (its grip
  # half: the 20 kg box needs 196 N a palm with the friction bound 0.5, the springs 8 cm past the
  # faces press 79.8 N; `--set safety.lift_check.enabled=true`), so the check is off here; every
  # other screen stays on
  lift_check:
    enabled: false
