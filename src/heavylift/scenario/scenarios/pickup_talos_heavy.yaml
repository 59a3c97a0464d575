# A heavy box on PAL TALOS, held on the forearms (docs/grasp.md): the box is squeezed between pads
# on the elbow links (talos.yaml's forearms:), so its weight passes through the elbows, shoulders
# and torso instead of the 3-6.6 N·m wrists that cap the palm hold at 2 kg; the squeeze follows
# the mass estimate (grasp.squeeze: estimate). Everything not given here is TALOS's pick-up
# (talos.yaml's pickup: section).
name: pickup_talos_heavy
description: >-
  PAL TALOS on its own feet lifts a 6 kg box of unknown mass, 0.44 m wide, held low and close
  between its forearms near the elbows, the squeeze from the mass estimate; BPB planner, two ankle
  F/T sensors, every safety screen on.
seed: 0
robot:
  spec: talos
object:
  mass: 6.0
  size: [0.16, 0.44, 0.16]
  # low and close (docs/robots-compared.md, "Where TALOS's torque goes"): at (0.30, 1.22) m the
  # elbows rose forward and the arm's own weight held arm_*_2_joint at 20-21 of its 22.32 N·m before
  # any box; 3 cm nearer and 10 cm lower the upper arms hang nearer vertical (arm_*_2 7 N·m at 6 kg)
  # and the squeeze's lever about the shoulders' vertical arm_*_1 axis is shorter. Nearer than
  # x 0.27 m the box's stand meets the knees.
  x: 0.27
  z: 1.12
  friction: 0.8
planner:
  # the box held near the chest: eq. 1's half-way point nearer the body than the palm pick-up's
  # 0.40 m, so the total CoM target follows the box a little instead of asking the locked-leg
  # robot's torso to lean back for it; the raised forearms lift the CoM to about 0.905 m
  s_x: 0.25
  u_z: 0.93
  l_z: 0.89
controller:
  # the palm pick-up's gains, softer in rotation (the forearm pads' orientation is held by the
  # shoulders and the elbow, which carry the box too) and softer on the CoM in x: with the legs
  # locked only the torso's pitch moves the CoM, and the palm pick-up's 3000 N/m held
  # torso_2_joint at its 78 N·m for the whole lift (docs/robots-compared.md)
  hand_stiffness: [800, 300, 800, 5, 5, 5]
  hand_damping: [60, 30, 60, 0.3, 0.3, 0.3]
  com_stiffness: [1000, 500, 500]
grasp:
  hold: forearms
  squeeze: estimate
  friction: 0.6
  safety_factor: 1.3
tasks:
  - {phase: settle, hold: 1.0}
  - {phase: approach, frame: object, left: [0.0, 0.28, 0.0], right: [0.0, -0.28, 0.0], move: 3.0, hold: 1.0}
  # the forearm pads 5 cm past the faces: the grip rule's force takes over from the springs once
  # they are blocked 2 cm short of their targets
  - {phase: grasp, frame: object, left: [0.0, 0.17, 0.0], right: [0.0, -0.17, 0.0], move: 2.0, hold: 1.5}
  - {phase: lift, raise: 0.08, move: 5.0, hold: 1.0}
  # straight up: a pull towards the chest held the shoulders' arm_*_1_joint at its 44.6 N·m
  # then eq. 8's feed-forward at the height of the first raise: asked 10 cm, the box rose 5.3 cm and
  # ended 49.98 mm from the target (tolerance 50 mm), the pads' springs pulling on what they could
  # not reach
  - {phase: lift, frame: object, left: [0.0, 0.17, 0.08], right: [0.0, -0.17, 0.08], move: 5.0,
     feedforward: true}
  - {phase: hold, hold: 5.0}
