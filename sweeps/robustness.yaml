# Issue 20: a random sample of pick-ups over mass, place, height and F/T noise, safety layer on,
# every other key at its default. Regenerate the README table with
#   uv run python benchmarks/robustness.py
scenario: pickup
random:
  n: 24
  seed: 20
  ranges:
    object.mass: [5, 30]
    object.x: [0.45, 0.70]
    object.z: [0.15, 0.35]
    sensor.ft_noise_std: [0, 3]
