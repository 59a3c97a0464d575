"""From a resolved scenario to the objects of a run: the scene's spec, the plant's friction and its
compensator, the task plan (segments), the controller (its kind from the registry) with its planner,
the safety monitor."""

from __future__ import annotations

from contextlib import contextmanager
from typing import Any, Callable, Iterator

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import Controller, ControllerParts, RunContext
from heavylift.core.control.registry import CONTROLLERS
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.control.friction import FrictionCompensator, FrictionSpec, JointFriction
from heavylift.core.control.grip import GripRule
from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.estimation.load_use import LoadUse
from heavylift.core.model import RobotModel, actuator_indices, layout_for, robot_model_path
from heavylift.core.planning.com_planners import ZPlanner
from heavylift.core.safety import SafetyMonitor
from heavylift.core.planning.sequencer import SIDES, Circle, Segment, TaskSequencer
from heavylift.core.estimation.zmp import DiskSupport, PolygonSupport, SupportShape
from heavylift.exceptions import ConfigError, ModelError, names_a_file
from heavylift.scenario.planners import planner_kind
from heavylift.robots import SupportRegion
from heavylift.robots.layout import RobotLayout
from heavylift.scenario.schema import Scenario
from heavylift.sim.scene import ObjectSpec, PlateSpec, SceneSpec


def robot_of(config: Scenario) -> RobotLayout:
    """The robot of a resolved scenario: ``robot.spec`` (a profile name or mapping YAML) with
    ``robot.model`` (an MJCF variant of it written for heavylift; empty: the mapping's own),
    squeezing with the pads ``grasp.hold`` names."""
    return layout_for(config.robot.spec, config.robot.model, config.grasp.hold)


def support_of(config: Scenario, robot: RobotLayout | None = None) -> SupportRegion:
    """The support region of a run: the scenario's plate (a disk of ``plate.radius``) for a robot
    on a plate, the robot's own soles' hull for ``support.kind: feet`` (``robot``: the run's robot,
    already resolved; default :func:`robot_of` the scenario)."""
    layout = robot if robot is not None else robot_of(config)
    if layout.support.kind == "plate":
        return SupportRegion("plate", float(config.plate.radius), None, None)
    return layout.support


def support_shape(region: SupportRegion) -> SupportShape:
    """The controller-side shape of a support region (:mod:`heavylift.core.estimation.zmp`): the plate's disk
    about the origin, or the soles' hull as a convex polygon."""
    if region.polygon is None:
        assert region.radius is not None
        return DiskSupport(region.radius)
    return PolygonSupport(region.polygon)


def sensed_mass(robot: RobotModel) -> float:
    """m_rob of the mass estimate (Sec. 3.2) [kg]: the mass the F/T sensors carry with nothing held.

    Under the base (a plate) the whole robot; above ankle sensors (feet) the robot less its feet,
    which stand on the floor below the sensors (:attr:`heavylift.robots.BuiltRobot.mass_above_ft`),
    scaled as the model's mass is (``robot.mass_error_kg``).
    """
    built = robot.layout.built
    if built is None or built.spec.support.kind != "feet":
        return robot.mass
    return robot.mass * built.mass_above_ft / built.mass


def scene_spec(config: Scenario) -> SceneSpec:
    """The plant of a resolved scenario."""
    obj = config.object
    plate = config.plate
    return SceneSpec(
        plate=PlateSpec(radius=plate.radius, thickness=plate.thickness, mass=plate.mass,
                        rim_contacts=plate.rim_contacts, friction=plate.friction),
        object=ObjectSpec(mass=obj.mass, size=tuple(obj.size), x=obj.x, y=obj.y, z=obj.z,  # type: ignore[arg-type]
                          friction=obj.friction, com_offset=tuple(obj.com_offset)) if obj.present else None,  # type: ignore[arg-type]
        robot_path=robot_model_path(config.robot.model),
        friction=plant_friction(config),
        robot=robot_of(config),
    )


def friction_spec(config: Scenario) -> FrictionSpec:
    """The scenario's ``friction`` section as a :class:`~heavylift.core.control.friction.FrictionSpec`."""
    f = config.friction
    return FrictionSpec(static_pct=f.static_pct, coulomb_pct=f.coulomb_pct, viscous_pct=f.viscous_pct,
                        stribeck_velocity=f.stribeck_velocity)


def plant_friction(config: Scenario) -> JointFriction | None:
    """The plant's joint friction (None when ``friction.enabled`` is false), from its torque limits."""
    if not config.friction.enabled:
        return None
    layout = robot_of(config)
    model = layout.model()
    limits = np.abs(model.actuator_ctrlrange[actuator_indices(model, layout.joint_names)]).max(axis=1)
    return friction_spec(config).per_joint(limits)


def friction_compensator(config: Scenario, robot: RobotModel) -> FrictionCompensator | None:
    """The controller's friction compensator (None when ``friction_compensation.enabled`` is false).

    It uses the ``friction`` section as the identified model, enabled in the plant or not, so a
    compensator for friction the plant lacks can be studied too.
    """
    c = config.friction_compensation
    if not c.enabled:
        return None
    return FrictionCompensator(friction_spec(config).per_joint(robot.torque_limit), scale=c.scale,
                               velocity_band=c.velocity_band, torque_band=c.torque_band, viscous=c.viscous)


def build_segments(config: Scenario, start: dict[str, NDArray[np.float64]]) -> list[Segment]:
    """Turn the scenario's task table into world-frame segments (object frame, 'raise' resolved)."""
    obj = config.object
    origin = np.array([obj.x, obj.y, obj.z])
    here = {side: np.asarray(start[side], dtype=float) for side in SIDES}
    segments = []
    for i, task in enumerate(config.tasks):
        targets: dict[str, Any] = {}
        for side in SIDES:
            given = task.target(side)
            if given is not None:
                p = np.asarray(given, dtype=float)
                targets[side] = p + origin if task.frame == "object" else p
            else:
                targets[side] = here[side].copy()
            if task.raise_ is not None:
                targets[side] = targets[side] + np.array([0.0, 0.0, task.raise_])
        circle = None
        c = task.circle
        if c is not None:
            circle = Circle(c.x, c.z, c.diameter, c.period, c.turns, c.y)
        moved = task.moves
        seg = Segment(phase=task.phase, left=tuple(targets["left"]) if moved else None,
                      right=tuple(targets["right"]) if moved else None,
                      move=float(task.move), hold=float(task.hold), circle=circle,
                      ramp=float(c.ramp) if c is not None else 0.0,
                      grip=task.grip)
        if moved and seg.move == 0:
            raise ConfigError(f"{config.source}: tasks[{i}] sets new targets but move is 0 s")
        segments.append(seg)
        if circle is None:
            here = targets
        else:
            here = {side: TaskSequencer.circle_point(seg, side, 0.0)[0] for side in SIDES}
    return segments


def controller_parts(config: Scenario, robot: RobotModel) -> ControllerParts:
    """What every controller of a resolved scenario is built from: the model, eq. 8's reference
    chain (its planner from the registry, :func:`~heavylift.scenario.planners.planner_kind`; the
    estimators), the gains."""
    p = config.planner
    dt = config.simulation.timestep
    est = config.estimator
    return ControllerParts(
        robot=robot, planner=p.build(), z_planner=ZPlanner(u_z=p.u_z, l_z=p.l_z, s_z=p.s_z, k_z=p.k_z),
        gains=config.controller.gains, estimator=MassEstimator(sensed_mass(robot), cutoff_hz=est.cutoff_hz, dt=dt),
        smoothing_tau=p.tau, mass_compensation=p.mass_compensation and planner_kind(p.kind).compensates_mass, dt=dt,
        friction_compensator=friction_compensator(config, robot),
        load_estimator=LoadEstimator(robot, cutoff_hz=est.cutoff_hz, dt=dt),
        grip=GripRule(config.grasp.settings, dt) if config.grasp.squeeze == "estimate" else None)


def run_context(config: Scenario) -> RunContext:
    """What the rest of a resolved scenario tells its controller: the support region (the plate's
    disk or the soles' polygon), the balance watch's pause margin, the uses of the load estimate."""
    est, p = config.estimator, config.planner
    return RunContext(support=support_of(config), zmp_margin=float(config.safety.balance.zmp_pause_margin_m),
                      load_use=LoadUse(load_com=est.load_com, momentum=est.momentum,
                                       y_compensation=p.y_compensation, lever_split=config.controller.lever_split))


def build_controller(config: Scenario, robot: RobotModel) -> Controller:
    """The controller of a resolved scenario: its ``controller.kind``'s class in
    :data:`~heavylift.core.control.registry.CONTROLLERS`, with its ``controller.KIND`` settings."""
    cls = CONTROLLERS[config.controller.kind]
    controller: Controller = cls.build(controller_parts(config, robot), config.controller.settings_of(cls.kind),
                                       run_context(config))
    return controller


@contextmanager
def naming_the_model(config: Scenario) -> Iterator[None]:
    """Make a model error that does not say which file it is about name the scenario's robot.model."""
    try:
        yield
    except ModelError as err:
        path = config.robot.model
        if (path and path in str(err)) or names_a_file(str(err)):
            raise
        raise ModelError(f"{config.source}: robot.model ({path or 'the shipped robot'}): {err}") from None


def build_safety_monitor(config: Scenario, controller: Controller, sequencer: TaskSequencer,
                         epsilon: Callable[[float], float]) -> SafetyMonitor | None:
    """The safety monitor of a resolved scenario config (None when ``safety.enabled`` is false)."""
    section = config.safety
    if not section.enabled:
        return None
    return SafetyMonitor(section.settings, controller, sequencer, epsilon,
                         radius=config.plate.radius, watch_from_s=config.estimator.tare_s,
                         sensor_height=controller.robot.base_height, support=support_shape(support_of(config)))
