# Issue 25: the robustness sweep of sweeps/robustness_talos.yaml (PAL TALOS's own pick-up, on its
# feet) with the QP controller, safety layer on, every other key at its default; the same 24 boxes as the eq. 8 sweep.
#   uv run python benchmarks/robustness.py --spec sweeps/robustness_talos_qp.yaml --out runs/robustness_talos_qp
scenario: pickup_talos
base:
  controller.kind: qp
random:
  n: 24
  seed: 20
  ranges:
    object.mass: [1, 3]
    object.x: [0.30, 0.36]
    object.z: [0.95, 1.05]
    sensor.ft_noise_std: [0, 3]
