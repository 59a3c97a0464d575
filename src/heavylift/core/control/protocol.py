"""What the control loop, the log and the safety layer may ask of any controller.

A controller is registered by its ``controller.kind`` in :data:`heavylift.core.control.registry.CONTROLLERS`
and built there from :class:`ControllerParts` (what every controller is made of: the model, eq. 8's
reference chain, the gains) and a :class:`RunContext` (what the rest of the scenario says: the
support region, the balance watch's margin, the uses of the load estimate). Nothing outside
``core/control/`` reads more of a controller than :class:`Controller` declares.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar, Protocol

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.friction import FrictionCompensator
from heavylift.core.control.grip import GripRule
from heavylift.core.control.reference_chain import ReferenceChain
from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.estimation.load_use import LoadUse
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import ComPlanner, ZPlanner
from heavylift.core.tasks.stack import PostureTask, TaskStack
from heavylift.robots.support import SupportRegion


class Controller(Protocol):
    """A whole-body controller as the loop (:mod:`heavylift.core.loop`), the recorder
    (:mod:`heavylift.core.recorder`) and the safety layer (:mod:`heavylift.core.safety`) see it."""

    #: the ``controller.kind`` it is registered under
    kind: ClassVar[str]
    #: the keys :meth:`stats` adds to a run's summary (null in a run of another controller)
    summary_keys: ClassVar[tuple[str, ...]]

    robot: RobotModel  #: the controller's own model (encoders in)
    dt: float  #: control period [s]
    #: eq. 8's reference chain: the estimates, the planners, the CoM reference it tracks
    chain: ReferenceChain
    #: the task frames it tracks, in the rows of the model's stacked Jacobian
    tasks: TaskStack
    posture_task: PostureTask
    posture: NDArray[np.float64]  #: the joint posture it pulls towards [rad]
    #: this tick's base F/T wrench (F [N], M [N·m]), set by the loop before :meth:`step`
    ft_wrench: NDArray[np.float64] | None
    mass_estimate: float  #: m̂_obj this tick [kg] (the safety layer may hold it)
    palm_force_z: NDArray[np.float64]  #: vertical force commanded at each palm, left/right [N]
    palm_spring_z: float  #: the palms' springs' summed vertical force [N]
    squeeze: NDArray[np.float64]  #: the squeeze's demand, capacity and applied force [N] (NaN: none)

    def step(self, q: NDArray[np.float64], qdot: NDArray[np.float64], ft_force_z: float, targets: Any,
             epsilon: float, wrench: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """One tick: encoders, F_z [N], the palm targets and eq. 8's ε in; torques [N·m] out."""
        ...

    def reset(self) -> None:
        """Forget the smoothing state."""
        ...

    def stats(self) -> dict[str, Any]:
        """The run summary's keys of this controller (:attr:`summary_keys`)."""
        ...

    # the reference chain's parts and outputs, as the log and the safety layer read them
    @property
    def estimator(self) -> MassEstimator: ...
    @property
    def load_estimator(self) -> LoadEstimator | None: ...
    @property
    def planner(self) -> ComPlanner | None: ...
    @property
    def z_planner(self) -> ZPlanner: ...
    @property
    def load_use(self) -> LoadUse: ...
    @property
    def mass_compensation(self) -> bool: ...
    @property
    def x_obj(self) -> float: ...
    @property
    def z_obj(self) -> float: ...
    @property
    def com_target(self) -> NDArray[np.float64]: ...
    @property
    def com_reference_x(self) -> float: ...
    @property
    def com_desired(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class ControllerParts:
    """What every controller is built from: the model, the parts of eq. 8's reference chain, gains."""

    robot: RobotModel
    planner: ComPlanner | None
    z_planner: ZPlanner
    gains: Any  #: :class:`heavylift.core.control.whole_body.ControllerGains`
    estimator: MassEstimator
    smoothing_tau: float  #: τ of eq. 6 [s]
    mass_compensation: bool
    dt: float  #: [s]
    friction_compensator: FrictionCompensator | None
    load_estimator: LoadEstimator | None
    grip: GripRule | None

    def arguments(self) -> tuple[tuple[Any, ...], dict[str, Any]]:
        """The positional and keyword arguments of :class:`~heavylift.core.control.whole_body.WholeBodyController`."""
        return ((self.robot, self.planner, self.z_planner, self.gains, self.estimator),
                dict(smoothing_tau=self.smoothing_tau, mass_compensation=self.mass_compensation, dt=self.dt,
                     friction_compensator=self.friction_compensator, load_estimator=self.load_estimator,
                     **({} if self.grip is None else {"grip": self.grip})))


@dataclass(frozen=True)
class RunContext:
    """What the rest of a scenario tells a controller: the support, the balance rule, the load's uses."""

    support: SupportRegion  #: the plate's disk or the soles' polygon
    zmp_margin: float  #: the balance watch's pause margin [m] (``safety.balance.zmp_pause_margin_m``)
    load_use: LoadUse  #: the uses of the load estimate the scenario asks for
