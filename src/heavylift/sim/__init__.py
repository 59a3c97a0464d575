"""The MuJoCo plant: scene, simulated robot and sensors, fault injection, the run driver."""
