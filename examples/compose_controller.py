"""heavylift composed by hand, no scenario file: planner, estimator, tasks, controller, loop, plant.

    uv run python examples/compose_controller.py [MASS_KG]

The BPB-CoM planner (eqs. 1-2), the base F/T mass estimator (eq. 5), the palm task table and the
eq. 8 controller run in the 1 kHz loop against the simulated robot on its loose plate.
"""

import sys

import mujoco
import numpy as np

from heavylift.core.control.whole_body import ControllerGains, WholeBodyController
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.loop import ControlLoop
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import ZPlanner, make_planner
from heavylift.core.planning.sequencer import Segment, TaskSequencer
from heavylift.io.runlog import RunLog
from heavylift.sim.plant import FtSensor, SimulatedRobot, settle_plant
from heavylift.sim.scene import ObjectSpec, PlateSpec, SceneSpec, build_scene

DT = 0.001  # control period and physics step [s]
mass = float(sys.argv[1]) if len(sys.argv) > 1 else 20.0  # the controller never reads it
plate = PlateSpec(radius=0.25, thickness=0.02)
scene = build_scene(SceneSpec(plate=plate, object=ObjectSpec(mass=mass, x=0.6, y=0.0, z=0.2)))
scene.model.opt.timestep = DT

robot = RobotModel(base_height=plate.thickness)  # the controller's own fixed-base model
home = robot.home_pose()
robot.update(home, np.zeros(len(home)))
start = {side: robot.palm_position(side).copy() for side in ("left", "right")}
tasks = [Segment("settle", hold=1.0),  # the F/T tare, nothing in the palms
         Segment("approach", left=(0.6, 0.20, 0.2), right=(0.6, -0.20, 0.2), move=3.0, hold=1.0),
         Segment("grasp", left=(0.6, -0.15, 0.2), right=(0.6, 0.15, 0.2), move=2.0, hold=1.5),
         Segment("lift", left=(0.6, -0.15, 0.28), right=(0.6, 0.15, 0.28), move=5.0, hold=1.0),
         Segment("lift", left=(0.2, -0.20, 0.6), right=(0.2, 0.20, 0.6), move=5.0),
         Segment("hold", hold=2.0)]
sequencer = TaskSequencer(tasks, start)
controller = WholeBodyController(robot, make_planner("bpb", u_x=0.23), ZPlanner(), ControllerGains(),
                                 MassEstimator(robot.mass, cutoff_hz=2.0, dt=DT), smoothing_tau=0.5, dt=DT)
steps = int(round(sequencer.duration / DT)) + 1
log = RunLog(steps, list(dict.fromkeys(seg.phase for seg in tasks)), robot.num_joints)
loop = ControlLoop(controller, sequencer, log, sensor_height=plate.thickness, tare_s=1.0)

data = mujoco.MjData(scene.model)
settle_plant(scene, data, home)
plant = SimulatedRobot(scene, data, FtSensor(scene, 0.0, 0.0, np.random.default_rng(0)))
for k in range(steps):
    plant.observe(log, loop.step(plant, k * DT))
    plant.wait_for_next_tick()

out = log.arrays()
print(f"{mass:.0f} kg box: estimated {out['mass_estimate'][-1]:.2f} kg, "
      f"raised to z = {out['object_pos'][-1, 2]:.2f} m, "
      f"peak |ZMP x| {np.nanmax(np.abs(out['zmp_contact'][:, 0])):.3f} m of {plate.radius} m")
