# Issue 20's reported cases, against which the fix is measured: a 20.9 kg box at x 0.665 m,
# z 0.25 m tipped the plate (2.1 deg) while the balance guard predicted 4.6 cm of margin; a
# 25.7 kg lift at x 0.632 m raised a false ft_step (the box's weight arriving, z 0.30 here).
#   uv run python benchmarks/robustness.py --spec sweeps/issue20_cases.yaml --out runs/issue20_cases
scenario: pickup
grid:
  object.mass: [20.9, 25.7]
  object.x: [0.632, 0.665]
  object.z: [0.25, 0.30]
  sensor.ft_noise_std: [0.0, 1.5]
