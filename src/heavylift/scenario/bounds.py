"""Physical bounds of a scenario that no single field can state: reach, run length, filter rate.

:data:`heavylift.scenario.schema.SCHEMA` bounds every field on its own (e.g. ``object.mass`` in (0, 1000]
kg, ``simulation.timestep`` in [0.1, 5] ms); :func:`check_physical` adds the rules that need
several fields or the robot model, each one line naming the field:

* **reach**: the box, and every palm target of the task list, must lie within the arm's reach
  from the first joint of its chain (the waist): the sum of the distances between consecutive
  joint axes from that joint out to the palm site, read from the robot's MJCF. No pose of the
  chain puts the palm farther than that, so a target beyond it is unreachable (``object.x: 10``
  would otherwise be a run that leans out until it tips).
* **run length**: the task list's simulated time, at one log row per control tick, must fit
  :data:`MAX_LOG_ROWS` rows (the log is preallocated: 40 s at a 0.1 µs step is 30 GiB).
* **F/T filter**: ``estimator.cutoff_hz`` below half the control rate (Nyquist).
* **tare**: the first task segment is a hold of at least ``estimator.tare_s``.
"""

from __future__ import annotations

import functools
import math
import numpy as np

from heavylift.exceptions import ConfigError, ModelError, names_a_file
from heavylift.scenario.schema import Scenario

#: Most log rows (control ticks) a run may preallocate: about 1.3 GB of log.
MAX_LOG_ROWS = 2_000_000
#: Reach beyond the chain's length still accepted: the plate slides and the palm has a thickness [m].
REACH_SLACK_M = 0.10


def log_row_bytes(config: Scenario) -> int:
    """Bytes of one log row of the scenario's robot (every channel of :data:`heavylift.io.runlog.CHANNELS`
    at its number of mapped joints)."""
    from heavylift.io.runlog import row_bytes
    from heavylift.robots import load_robot_spec

    return row_bytes(len(load_robot_spec(config.robot.spec).joint_names))


def task_duration(config: Scenario) -> float:
    """Simulated time of the task list [s]: moves, holds and circles (an abort may add to it)."""
    total = 0.0
    for task in config.tasks:
        total += float(task.move) + float(task.hold)
        circle = task.circle
        if circle is not None:
            total += float(circle.period) * float(circle.turns) + 2 * float(circle.ramp)
    return total


def log_rows(config: Scenario) -> int:
    """Control ticks (log rows) of the run's plan."""
    return int(task_duration(config) / config.simulation.timestep) + 1


def run_folder_bytes(config: Scenario, video: bool = False) -> int:
    """A generous estimate of a run folder's size [bytes]: the log, the plots (and the video)."""
    log = log_rows(config) * (log_row_bytes(config) + 16)
    return int(log + 8 * 2**20 + (task_duration(config) * 0.5 * 2**20 if video else 0))


@functools.lru_cache(maxsize=8)
def arm_reach(model: str, plate_thickness: float, spec: str = "", hold: str = "palms"
              ) -> dict[str, tuple[tuple[float, float, float], float]]:
    """Per arm: the world position of its chain's first joint axis [m] and the chain's length [m].

    The robot is the one ``robot.spec`` and ``robot.model`` name, holding with ``hold``'s pads
    (``grasp.hold``). The chain runs from the palm (or forearm pad) site's body up to the robot
    base; its length is the sum of the distances between consecutive joint anchors and from the
    last one to the palm site, in the model's rest pose (the distances do not depend on the pose).
    """
    import mujoco

    from heavylift.core.model import layout_for

    layout = layout_for(spec, model, hold)
    path = layout.source
    mj = layout.model()
    data = mujoco.MjData(mj)
    mujoco.mj_kinematics(mj, data)
    base = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, layout.base)
    out: dict[str, tuple[tuple[float, float, float], float]] = {}
    for side, site_name in layout.palm_sites.items():
        site = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_SITE, site_name)
        if base < 0:
            raise ModelError(f"{path}: robot model has no body named '{layout.base}'")
        if site < 0:
            raise ModelError(f"{path}: robot model has no site named '{site_name}'")
        joints: list[int] = []
        body = int(mj.site_bodyid[site])
        while body > 0 and body != base:
            adr, num = int(mj.body_jntadr[body]), int(mj.body_jntnum[body])
            joints.extend(range(adr + num - 1, adr - 1, -1) if num > 0 else [])
            body = int(mj.body_parentid[body])
        points = [data.xanchor[j].copy() for j in reversed(joints)] + [data.site_xpos[site].copy()]
        length = float(sum(np.linalg.norm(b - a) for a, b in zip(points[:-1], points[1:])))
        root = points[0] - data.xpos[base] + np.array([0.0, 0.0, plate_thickness + layout.lift])
        out[side] = ((float(root[0]), float(root[1]), float(root[2])), length)
    return out


def support_front_edge(config: Scenario) -> float:
    """The support region's front edge x [m] (the planners' default u_x before the margin): the
    plate's radius for a robot on a plate, the soles' hull's front edge for ``support.kind: feet``."""
    from heavylift.core.model import layout_for

    layout = layout_for(config.robot.spec, config.robot.model)
    if layout.support.kind == "plate":
        return float(config.plate.radius)
    return float(layout.support.front_edge_x)


def _box_centre(config: Scenario) -> np.ndarray:
    obj = config.object
    return np.array([obj.x, obj.y, obj.z], dtype=float)


def _targets(config: Scenario) -> list[tuple[str, str, np.ndarray]]:
    """(field, side, point) of every palm target the task list names, in the world frame [m]."""
    centre = _box_centre(config)
    found = []
    for i, task in enumerate(config.tasks):
        frame_origin = centre if task.frame == "object" else np.zeros(3)
        for side in ("left", "right"):
            target = task.target(side)
            if target is not None:
                found.append((f"tasks[{i}].{side}", side, frame_origin + np.asarray(target, dtype=float)))
        circle = task.circle
        if circle is not None:
            r = float(circle.diameter) / 2
            y = float(circle.y)
            for dx, dz in ((r, 0.0), (-r, 0.0), (0.0, r), (0.0, -r)):
                point = np.array([float(circle.x) + dx, y, float(circle.z) + dz])
                for side, sign in (("left", 1.0), ("right", -1.0)):
                    found.append((f"tasks[{i}].circle", side, point * np.array([1.0, sign, 1.0])))
    return found


def _reach(where: str, config: Scenario) -> dict[str, tuple[tuple[float, float, float], float]]:
    """:func:`arm_reach` of the scenario's robot and hold; a broken mapping is one line naming the field."""
    from heavylift.exceptions import RobotSpecError, excerpt

    hold, spec, model = config.grasp.hold, config.robot.spec, config.robot.model
    try:
        return arm_reach(model, float(config.plate.thickness), spec, hold)
    except RobotSpecError as err:  # the mapping itself is broken: say which field named it
        if hold != "palms" and "forearms:" in str(err):
            raise ConfigError(f"{where}: grasp.hold: forearms needs forearm pads in the robot's mapping "
                              f"({excerpt(spec)} has no forearms: section)") from None
        if names_a_file(str(err)):  # the mapping's own line names its file and key: one file, not two
            raise ConfigError(str(err)) from None
        raise ConfigError(f"{where}: robot.spec ({excerpt(spec)}): {err}") from None
    except ModelError:
        if hold != "palms" and model:
            raise ConfigError(f"{where}: grasp.hold: forearms cannot run on robot.model "
                              f"{excerpt(model)}: leave robot.model empty") from None
        raise


def check_reach(where: str, config: Scenario) -> None:
    """The box and every palm target within the arms' reach (see the module docstring)."""
    reach = _reach(where, config)
    if not reach:
        return
    obj = config.object
    if obj.present:
        centre = _box_centre(config)
        half = np.asarray(obj.size, dtype=float) / 2
        far = []
        for root, length in reach.values():
            nearest = np.clip(np.asarray(root), centre - half, centre + half)
            far.append((float(np.linalg.norm(nearest - root)), length))
        distance, length = min(far)
        if distance > length + REACH_SLACK_M:
            raise ConfigError(f"{where}: object.x, object.y, object.z: the box at ({obj.x:g}, {obj.y:g}, "
                              f"{obj.z:g}) m is {distance:.2f} m from the arms' first joint, beyond their "
                              f"reach of {length:.2f} m")
    for key, side, point in _targets(config):
        if side not in reach:
            continue
        root, length = reach[side]
        distance = float(np.linalg.norm(point - np.asarray(root)))
        if distance > length + REACH_SLACK_M:
            raise ConfigError(f"{where}: {key}: the {side} palm target ({point[0]:.2f}, {point[1]:.2f}, "
                              f"{point[2]:.2f}) m is {distance:.2f} m from the arm's first joint, beyond its "
                              f"reach of {length:.2f} m")


def check_physical(where: str, config: Scenario) -> None:
    """Every rule of the module docstring; raises one :class:`ConfigError` line naming the field."""
    sim, est = config.simulation, config.estimator
    nyquist = 0.5 / sim.timestep
    if est.cutoff_hz >= nyquist:
        raise ConfigError(f"{where}: estimator.cutoff_hz must be below half the control rate "
                          f"({nyquist:g} Hz at simulation.timestep {sim.timestep:g} s), got {est.cutoff_hz:g}")
    first = config.tasks[0] if config.tasks else None
    first_hold = float(first.hold) if first is not None else 0.0
    if first is None or first.move or first.circle is not None or first_hold < est.tare_s - 1e-9:
        raise ConfigError(f"{where}: estimator.tare_s ({est.tare_s:g} s) must fit in the first task segment, "
                          f"a hold with nothing in the palms (tasks[0] holds {first_hold:g} s)")
    rows = log_rows(config)
    if not math.isfinite(task_duration(config)) or rows > MAX_LOG_ROWS:
        raise ConfigError(f"{where}: tasks, simulation.timestep: {task_duration(config):g} s of tasks at "
                          f"{sim.timestep:g} s a tick is {rows} log rows, more than {MAX_LOG_ROWS} "
                          f"(about {MAX_LOG_ROWS * log_row_bytes(config) / 2**30:.1f} GiB of log)")
    check_stand_clear(where, config)
    check_reach(where, config)


def check_stand_clear(where: str, config: Scenario) -> None:
    """The stand under the box (0.8 x 0.6 of the box's footprint, :func:`heavylift.sim.world.add_object`)
    must stand on the floor clear of the loose plate: a stand through the plate would throw it
    and the robot on it at the first tick."""
    obj = config.object
    if not obj.present:
        return
    from heavylift.core.model import layout_for

    if layout_for(config.robot.spec, config.robot.model, config.grasp.hold).support.kind != "plate":
        return
    half = np.array([0.4 * obj.size[0], 0.3 * obj.size[1]])
    centre = np.array([obj.x, obj.y], dtype=float)
    nearest = np.clip(np.zeros(2), centre - half, centre + half)  # the stand's point nearest the plate's centre
    radius = float(config.plate.radius)
    if float(np.linalg.norm(nearest)) < radius:
        raise ConfigError(f"{where}: object.x, object.y: the stand under the box at ({obj.x:g}, {obj.y:g}) m "
                          f"reaches {np.linalg.norm(nearest):.3f} m from the plate's centre, inside its radius of "
                          f"{radius:g} m: move the box out (its stand spans 80 % of object.size in x, 60 % in y)")
