"""``heavylift view SCENARIO``: the closed-loop run, live in MuJoCo's interactive viewer.

The physics steps at the control period (1 ms) while the window is redrawn at display rate:
:class:`RealTimePacer` holds simulated time to wall time (sleeping when the simulation is ahead,
forgetting the debt when it falls behind) and asks for a redraw about every 1/60 s. The marks of
the rendered video (measured ZMP red, robot CoM black, the support's boundary yellow: the
plate's edge or the soles' hull) are drawn too.
Nothing is written; ``heavylift run`` makes the run folder.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from typing import Any, Callable

import mujoco
import numpy as np

from heavylift.cli.commands.run import add_scenario_arguments
from heavylift.exceptions import ParameterError, RenderError
from heavylift.robots.layout import RobotLayout

DISPLAY_HZ = 60.0


class RealTimePacer:
    """Keeps simulated time in step with wall time and says when a frame is due.

    Call :meth:`tick` after every physics step with the simulated time, and :meth:`redrawn`
    with the wall time each redraw took. A frame is due when a display period has passed in
    simulated or in wall time; before it, the pacer sleeps until the wall clock has caught up
    with the simulation (``speed`` times real time). A simulation slower than that is never
    hurried later: a lag over ``max_lag_s`` is forgiven. Where redraws are slow (software
    OpenGL), frames are spaced so that redrawing takes at most ``redraw_share`` of the time.

    Args:
        display_hz: Redraw rate [Hz].
        speed: Simulated seconds per wall second.
        max_lag_s: Lag behind the wall clock that is forgiven rather than made up [s].
        redraw_share: Largest fraction of wall time spent redrawing.
        clock: Wall clock [s] (injectable for tests).
        sleep: Sleeps the given seconds (injectable for tests).
    """

    def __init__(self, display_hz: float = DISPLAY_HZ, speed: float = 1.0, max_lag_s: float = 0.2,
                 redraw_share: float = 0.5, clock: Callable[[], float] = time.perf_counter,
                 sleep: Callable[[float], None] = time.sleep) -> None:
        if not display_hz > 0 or not speed > 0 or not 0 < redraw_share <= 1:
            raise ParameterError(f"display rate and speed must be > 0 and redraw_share in (0, 1], got "
                                 f"{display_hz} Hz, {speed} and {redraw_share}")
        self.period = 1.0 / display_hz
        self.speed = speed
        self.max_lag_s = max_lag_s
        self.redraw_share = redraw_share
        self.clock = clock
        self._sleep = sleep
        self._origin = math.nan  # wall time at simulated time 0
        self._last_sim = -math.inf
        self._last_wall = -math.inf
        self._redraw_s = 0.0

    @property
    def frame_gap(self) -> float:
        """Least wall time between two frames [s]: the display period, or more if redraws are slow."""
        return max(self.period, self._redraw_s / self.redraw_share)

    def tick(self, sim_time: float) -> bool:
        """True when the caller should redraw now (after the pacer has slept as needed)."""
        now = self.clock()
        gap = self.frame_gap
        if math.isnan(self._origin):
            self._origin = now - sim_time / self.speed
        elif sim_time - self._last_sim < gap * self.speed and now - self._last_wall < gap:
            return False
        lead = self._origin + sim_time / self.speed - now
        if lead > 0:
            self._sleep(lead)
            now = self.clock()
        elif -lead > self.max_lag_s:
            self._origin = now - sim_time / self.speed
        self._last_sim, self._last_wall = sim_time, now
        return True

    def redrawn(self, seconds: float) -> None:
        """Record what the last redraw cost [s] (smoothed over a few frames)."""
        self._redraw_s = seconds if self._redraw_s == 0 else 0.7 * self._redraw_s + 0.3 * seconds


class LiveView:
    """The ``on_step`` hook of :func:`heavylift.sim.runner.run_scenario` that draws a viewer.

    The window opens on the first step (when the plant exists); every due frame redraws it with
    the ZMP and CoM marks. Returns False, which stops the run, once the window is closed.

    Args:
        launch: Opens a passive viewer for (model, data): :func:`mujoco.viewer.launch_passive`,
            or a stand-in for tests.
        pacer: Decides when to redraw and keeps real time.
        robot: The run's robot (what it stands on, its base and F/T sensors, for the marks).
    """

    def __init__(self, launch: Callable[[mujoco.MjModel, mujoco.MjData], Any], pacer: RealTimePacer,
                 robot: RobotLayout) -> None:
        self._launch = launch
        self.pacer = pacer
        self.robot = robot
        self.viewer: Any = None
        self.frames = 0
        self._marks: Callable[[mujoco.MjData], None] | None = None

    def __call__(self, model: mujoco.MjModel, data: mujoco.MjData) -> bool:
        if self.viewer is None:
            self.viewer = self._launch(model, data)
            self._marks = _mark_drawer(model, self.viewer, self.robot)
        if not self.viewer.is_running():
            return False
        if self.pacer.tick(float(data.time)):
            start = self.pacer.clock()
            if self._marks is not None:
                self._marks(data)
            self.viewer.sync()
            self.pacer.redrawn(self.pacer.clock() - start)
            self.frames += 1
        return True


def _mark_drawer(model: mujoco.MjModel, viewer: Any, robot: RobotLayout) -> Callable[[mujoco.MjData], None] | None:
    """Draws the F/T ZMP, the robot CoM and the support boundary (plate edge or soles' hull) into
    ``viewer.user_scn`` (if it has one)."""
    from heavylift.core.estimation.zmp import zmp_from_wrench
    from heavylift.reports.replay import SupportMarks, draw_marks

    scene = getattr(viewer, "user_scn", None)
    base = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, robot.base)
    if scene is None or base < 0:
        return None
    support = SupportMarks.of(model, robot)
    wrench = _plant_wrench(model, robot)
    # the wrench is taken at the base origin: on a plate the sensor sits there, its top face the
    # plate's (plane_z is half the plate's thickness); on feet the soles are plane_z below it
    height = robot.lift + 2 * support.plane_z if support.kind == "plate" else -support.plane_z

    def draw(data: mujoco.MjData) -> None:
        # the plant's own readings, for the eye only: the controller never sees this hook
        force, torque = wrench(data)
        zmp = zmp_from_wrench(force, torque, height)
        rotation = data.xmat[support.body].reshape(3, 3)
        com = rotation.T @ (data.subtree_com[base] - data.xpos[support.body])
        scene.ngeom = 0
        draw_marks(scene, data, support, np.asarray(zmp, dtype=float), com)

    return draw


def _plant_wrench(model: mujoco.MjModel, robot: RobotLayout
                  ) -> Callable[[mujoco.MjData], tuple[np.ndarray, np.ndarray]]:
    """The support's wrench on the robot at its base [N, N·m], from the plant's F/T sensors, noiseless:
    the plate's sensor as it reads, or the ankle sensors summed (:class:`heavylift.sim.feet.AnkleFtSensors`)."""
    if robot.support.kind == "feet" and robot.built is not None:
        from heavylift.sim.feet import AnkleFtSensors

        ankles = AnkleFtSensors(model, robot.built, 0.0, 0.0, np.random.default_rng(0))

        def summed(data: mujoco.MjData) -> tuple[np.ndarray, np.ndarray]:
            value = ankles.read(data)
            return value[:3], value[3:]

        return summed
    force_name, torque_name = robot.ft_sensors[0]
    fa = int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, force_name)])
    ta = int(model.sensor_adr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SENSOR, torque_name)])
    return lambda data: (data.sensordata[fa:fa + 3], data.sensordata[ta:ta + 3])


def has_display() -> bool:
    """Whether a window can be opened: always on macOS and Windows, with X11 or Wayland on Linux."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _launch_passive(model: mujoco.MjModel, data: mujoco.MjData) -> Any:
    import mujoco.viewer

    try:
        return mujoco.viewer.launch_passive(model, data, show_left_ui=False, show_right_ui=False)
    except Exception as err:  # noqa: BLE001 - GLFW and platform errors come in many types
        raise RenderError(f"could not open MuJoCo's viewer: {' '.join(str(err).split())}") from None


def _view(args: argparse.Namespace) -> int:
    from heavylift.scenario.changes import parse_sets
    from heavylift.scenario.load import load_scenario
    from heavylift.sim.factories import robot_of
    from heavylift.sim.runner import run_scenario

    config = load_scenario(args.scenario, parse_sets(args.overrides), planner=args.planner, seed=args.seed)
    if not 0.01 <= args.speed <= 100:
        raise ParameterError(f"--speed must be in [0.01, 100] simulated seconds per wall second, got {args.speed}")
    pacer = RealTimePacer(speed=args.speed)
    if not has_display():
        raise RenderError("heavylift view needs a display (neither DISPLAY nor WAYLAND_DISPLAY is set); "
                          "headless, use 'heavylift run SCENARIO --video' and open the run's report.html")
    live = LiveView(_launch_passive, pacer, robot_of(config))
    result = run_scenario(config, on_step=live)
    finished = result.log.size >= result.log.capacity
    print(f"{config.name} with planner {config.planner.kind}: "
          f"{'finished' if finished else 'stopped'} at t = {result.log.size * config.simulation.timestep:.1f} s")
    if live.viewer is not None and finished:
        print("close the window to exit")
        while live.viewer.is_running():
            time.sleep(1.0 / DISPLAY_HZ)
    if live.viewer is not None:
        live.viewer.close()
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("view", help="watch a scenario run live in MuJoCo's viewer (needs a display)")
    add_scenario_arguments(p)
    p.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    p.set_defaults(func=_view)
