# Issue 25: the robustness sweep of sweeps/robustness.yaml (kist19's Table 1 pick-up) with the QP
# controller: mass, place, height and F/T noise drawn at random, safety layer on, every other key at
# its default. The same 24 boxes as the eq. 8 sweep (same seed and ranges).
#   uv run python benchmarks/robustness.py --spec sweeps/robustness_qp.yaml --out runs/robustness_qp
scenario: pickup
base:
  controller.kind: qp
random:
  n: 24
  seed: 20
  ranges:
    object.mass: [5, 30]
    object.x: [0.45, 0.70]
    object.z: [0.15, 0.35]
    sensor.ft_noise_std: [0, 3]
