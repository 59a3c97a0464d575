"""Render the robot in its job pose beside the Table 1 box, offscreen, to docs/robot.png.

    MUJOCO_GL=egl uv run python examples/render_robot.py
"""

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import matplotlib.image
import mujoco

from heavylift.core.model import RobotModel
from heavylift.sim.scene import build_scene

scene = build_scene()
data = mujoco.MjData(scene.model)
data.qpos[scene.qpos_idx] = RobotModel().home_pose()
mujoco.mj_forward(scene.model, data)

camera = mujoco.MjvCamera()
camera.lookat[:] = (0.25, 0.0, 0.45)
camera.distance, camera.azimuth, camera.elevation = 2.2, 215.0, -18.0
with mujoco.Renderer(scene.model, 720, 960) as renderer:
    renderer.update_scene(data, camera)
    image = renderer.render()
out = Path(__file__).resolve().parents[1] / "docs" / "robot.png"
out.parent.mkdir(exist_ok=True)
matplotlib.image.imsave(out, image)
print(out)
