# The paper's Sec. 4.3 pick-up on PAL TALOS (robots/talos.yaml): torso 2 + arms 2x7 mapped, legs
# locked half-sitting, standing on its own soles (support.kind: feet) with one 6-axis F/T sensor per
# ankle, summed at the base for the mass estimate and the ZMP (heavylift.core.estimation.wrench_sum). The
# support region is the soles' convex hull: x from -0.119 to +0.091 m, so u_x = 0.091 - margin.
# The box, the gains and the task list are the profile's pick-up defaults (talos.yaml's `pickup:`
# section, docs/robot-mapping.md "Pick-up defaults"): `heavylift run pickup --robot talos` under
# its own name.
name: pickup_talos
description: >-
  PAL TALOS on its own feet: approach, squeeze and lift a 2 kg box of unknown mass, 0.30 m wide,
  at x 0.33 m, centre height 1.00 m; BPB planner, two ankle F/T sensors summed.
seed: 0
robot:
  spec: talos
