"""Eq. 8's reference chain, the component every controller uses: the base F/T mass estimate
(Sec. 3.2), the load estimate (issue 19), the object's place between the palms, the CoM planners
(eqs. 1-2), the mass-compensated reference (eq. 4) and its smoothing (eq. 6).

A controller (:class:`heavylift.core.control.protocol.Controller`) calls :meth:`ReferenceChain.estimate`
once a tick with the sensors, then :meth:`ReferenceChain.com_reference` with the palms' positions;
what it tracks is then in :attr:`ReferenceChain.com_desired`. Eq. 8 (:mod:`heavylift.core.control.whole_body`)
and the QP (:mod:`heavylift.core.control.qp.controller`) share it, so both follow the same CoM
reference from the same estimate.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from heavylift.core.estimation.load import LoadEstimator
from heavylift.core.estimation.load_use import LoadUse
from heavylift.core.estimation.mass import MassEstimator
from heavylift.core.model import RobotModel
from heavylift.core.planning.com_planners import ComPlanner, ZPlanner, compensated_reference
from heavylift.core.smoothing import FirstOrderLag
from heavylift.exceptions import ParameterError


class ReferenceChain:
    """The estimators, the planners and the smoothing of eqs. 1-7, with what they gave this tick.

    Args:
        robot: the controller's model (its mass m_rob [kg] and CoM [m]).
        planner: the x planner (BPB, BP or fixed), or ``None`` for no CoM task.
        z_planner: the z planner of eq. 2 (used unfiltered, eq. 7).
        estimator: the base-F/T mass estimator.
        smoothing_tau: τ of eq. 6 [s]; 0 feeds eq. 4 straight through.
        mass_compensation: eq. 4 with the estimated mass (False: x_ref = x_t).
        dt: control period [s].
        load_estimator: the load's mass and CoM from the whole wrench; None: not run.
        load_use: which uses of the load estimate the chain makes.

    Attributes (this tick's, for the log and the safety layer):
        mass_estimate: m̂_obj [kg]; x_obj, z_obj: the palms' midpoint x, z [m];
        com_target: x_t, z_t of eqs. 1-2 [m]; com_reference_x: x_ref of eq. 4 [m];
        com_desired: x_d, y_d, z_d of eqs. 6-7 [m] (NaN without a planner);
        load_com: the load's x, y eq. 4 used [m].
    """

    def __init__(self, robot: RobotModel, planner: ComPlanner | None, z_planner: ZPlanner,
                 estimator: MassEstimator, smoothing_tau: float, mass_compensation: bool = True,
                 dt: float = 0.001, load_estimator: LoadEstimator | None = None,
                 load_use: LoadUse | None = None) -> None:
        self.robot = robot
        self.planner = planner
        self.z_planner = z_planner
        self.estimator = estimator
        self.mass_compensation = mass_compensation
        self.load_estimator = load_estimator
        self.load_use = load_use or LoadUse()
        if load_estimator is None and self.load_use != LoadUse():
            raise ParameterError("the load estimate's uses (load_com, momentum, y_compensation, lever_split) need a "
                                 "load estimator")
        self._lag_y = FirstOrderLag(smoothing_tau, dt)
        self._lag = FirstOrderLag(smoothing_tau, dt)
        self._started = False
        self.x_obj = 0.0
        self.z_obj = 0.0
        self.com_target = np.zeros(2)  # x_t, z_t (eqs. 1-2), total CoM
        self.com_reference_x = 0.0  # eq. 4, robot CoM
        self.com_desired = np.zeros(3)  # eqs. 6-7, robot CoM
        self.mass_estimate = 0.0
        self.load_com = np.zeros(2)

    def reset(self) -> None:
        """Forget the smoothing state; the next tick starts the lag at the current reference."""
        self._started = False

    def estimate(self, q: NDArray[np.float64], qdot: NDArray[np.float64], ft_force_z: float,
                 wrench: NDArray[np.float64] | None) -> float:
        """The object's mass m̂_obj [kg] this tick, from F_z [N] (and the load estimator, fed the whole
        ``wrench`` when there is one); the model must be at ``q`` already."""
        m_obj = self.estimator.update(ft_force_z)
        use = self.load_use
        load = self.load_estimator
        if load is not None and wrench is not None:
            if self.estimator.frozen != load.frozen:  # the safety layer holds both estimates alike
                load.freeze() if self.estimator.frozen else load.unfreeze()
            load.update(q, qdot, wrench, model_current=True)  # robot.update(q, qdot) just ran
            if use.momentum and not self.estimator.frozen:
                m_obj = load.estimate
        self.mass_estimate = m_obj
        return m_obj

    def com_reference(self, palms: NDArray[np.float64], m_obj: float) -> NDArray[np.float64]:
        """The CoM reference chain of eqs. 1-7 from the palms' positions (2×3) [m] and m̂_obj [kg]:
        :attr:`com_desired` (NaN without a planner); returns the load's x, y the palms' feed-forward
        splits by [m] (the estimate, or the palms' midpoint)."""
        robot, use, load = self.robot, self.load_use, self.load_estimator
        mid = 0.5 * (palms[0] + palms[1])
        self.x_obj, self.z_obj = float(mid[0]), float(mid[2])
        estimate = load.com if load is not None else None
        if estimate is None or not (math.isfinite(estimate[0]) and math.isfinite(estimate[1])):
            estimate = mid[:2]
        load_xy = self.load_com  # eq. 4's load x: the estimate, or the paper's palms' midpoint
        load_xy[0] = estimate[0] if use.load_com else mid[0]
        load_xy[1] = estimate[1]
        if self.planner is not None:
            x_t = float(self.planner.x_target(self.x_obj))
            z_t = float(self.z_planner.z_target(self.z_obj))
            # eq. 4 with the load's CoM (the palms' midpoint unless the estimate is used)
            x_ref = compensated_reference(x_t, float(load_xy[0]), m_obj, robot.mass) if self.mass_compensation else x_t
            y_ref = 0.0
            if use.y_compensation and self.mass_compensation:
                # the total CoM over the support centre; the estimate's y (the midpoint's is 0 by symmetry)
                y_ref = compensated_reference(0.0, float(estimate[1]), m_obj, robot.mass)
            if not self._started:
                self._lag.reset(x_ref)
                self._lag_y.reset(y_ref)
                self._started = True
            x_d = self._lag.step(x_ref)
            y_d = self._lag_y.step(y_ref) if use.y_compensation else 0.0
            self.com_target[0], self.com_target[1] = x_t, z_t
            self.com_reference_x = x_ref
            desired = self.com_desired
            desired[0], desired[1], desired[2] = x_d, y_d, z_t
        else:
            self.com_target[:] = np.nan
            self.com_reference_x = np.nan
            self.com_desired[:] = np.nan
        return estimate


class UsesReferenceChain:
    """The reference chain's parts and outputs as a controller's own attributes, which the loop, the
    log and the safety layer read (:class:`heavylift.core.control.protocol.Controller`): a controller
    that holds its :class:`ReferenceChain` in ``chain`` inherits them from here."""

    chain: ReferenceChain
    @property
    def planner(self) -> ComPlanner | None:
        return self.chain.planner

    @property
    def z_planner(self) -> ZPlanner:
        return self.chain.z_planner

    @property
    def estimator(self) -> MassEstimator:
        return self.chain.estimator

    @property
    def load_estimator(self) -> LoadEstimator | None:
        return self.chain.load_estimator

    @property
    def load_use(self) -> LoadUse:
        return self.chain.load_use

    @property
    def mass_compensation(self) -> bool:
        return self.chain.mass_compensation

    @property
    def mass_estimate(self) -> float:
        """m̂_obj this tick [kg] (the safety layer may set it back to a held estimate)."""
        return self.chain.mass_estimate

    @mass_estimate.setter
    def mass_estimate(self, value: float) -> None:
        self.chain.mass_estimate = value

    @property
    def x_obj(self) -> float:
        return self.chain.x_obj

    @property
    def z_obj(self) -> float:
        return self.chain.z_obj

    @property
    def com_target(self) -> NDArray[np.float64]:
        return self.chain.com_target

    @property
    def com_reference_x(self) -> float:
        return self.chain.com_reference_x

    @property
    def com_desired(self) -> NDArray[np.float64]:
        return self.chain.com_desired

    @property
    def load_com(self) -> NDArray[np.float64]:
        return self.chain.load_com

