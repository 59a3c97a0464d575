"""The control loop's log as an observer of the tick: :class:`LogRecorder` writes one row of the
run log (:data:`heavylift.io.runlog.CHANNELS`) from what a tick read, commanded and computed.

The loop hands it a :class:`Tick` (time, plan time, phase, encoders, torques, wrench, gripper
command) with the robot, the controller and the safety layer the tick used; nothing in the loop
itself writes the log.

What follows from logged channels alone is not computed per tick but by :meth:`LogRecorder.finish`
after the run, over all rows at once (:data:`DERIVED`), with the same floating-point operations in
the same order as the per-tick formula, so the log is bit for bit the same.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from heavylift.io.runlog import RunLog

if TYPE_CHECKING:
    from heavylift.core.control.protocol import Controller
    from heavylift.core.control.whole_body import HandTargets


@dataclass
class Tick:
    """What one control tick read and commanded."""

    t: float  #: time [s]
    plan_time: float  #: plan (sequencer) time [s]
    phase: str
    q: NDArray[np.float64]  #: encoder positions as read [rad]
    qdot: NDArray[np.float64]  #: encoder velocities as read [rad/s]
    tau: NDArray[np.float64]  #: torques sent [N·m]
    wrench: NDArray[np.float64]  #: base F/T wrench as read: F [N], M [N·m]
    grip: bool | None  #: gripper command of the plan (None: none yet)
    targets: HandTargets  #: the palm targets the controller tracked


#: Channels :meth:`LogRecorder.finish` derives from other logged channels after the run.
DERIVED = ("zmp_ft",)


def zmp_ft_rows(ft: NDArray[np.float64], sensor_height: float) -> NDArray[np.float64]:
    """The F/T ZMP (x, y) [m] of every logged wrench row ``ft`` (F [N], M [N·m]; n x 6) at once:
    :func:`heavylift.core.estimation.zmp.zmp_from_wrench` of each row, p_x = −(M_y + h·F_x)/F_z,
    p_y = (M_x − h·F_y)/F_z, NaN where F_z <= 0 (or NaN). Element by element the same IEEE
    operations in the same order as the per-row formula: the same bits."""
    fz = ft[:, 2]
    loaded = fz > 0.0
    h = sensor_height
    out = np.full((len(ft), 2), np.nan)
    out[loaded, 0] = -(ft[loaded, 4] + h * ft[loaded, 0]) / fz[loaded]
    out[loaded, 1] = (ft[loaded, 3] - h * ft[loaded, 1]) / fz[loaded]
    return out


class LogRecorder:
    """Writes each tick into ``log``; ``sensor_height`` [m] places the F/T ZMP (eq. 5 from the wrench).

    Call :meth:`finish` once the run is over (and before reading :data:`DERIVED` channels).
    """

    def __init__(self, log: RunLog, sensor_height: float) -> None:
        self.log = log
        self.sensor_height = sensor_height
        self._phase_index = {name: i for i, name in enumerate(log.phases)}
        self._derived = 0  # rows whose DERIVED channels are filled

    def finish(self) -> None:
        """Fill the :data:`DERIVED` channels of the rows recorded since the last call."""
        log, start = self.log, self._derived
        if log.size > start:
            cols = log.data
            cols["zmp_ft"][start:log.size] = zmp_ft_rows(cols["ft"][start:log.size], self.sensor_height)
        self._derived = log.size

    def record(self, tick: Tick, robot: Any, ctrl: Controller, supervisor: Any) -> int:
        """Write ``tick`` and what ``ctrl`` computed from it; returns the log row."""
        i = self.log.row()
        cols = self.log.data
        cols["t"][i] = tick.t
        cols["plan_time"][i] = tick.plan_time
        phase = tick.phase
        if phase not in self._phase_index:  # the safety layer's own phases (abort, safe)
            self._phase_index[phase] = len(self.log.phases)
            self.log.phases.append(phase)
        cols["phase"][i] = self._phase_index[phase]
        cols["q"][i] = tick.q
        cols["qdot"][i] = tick.qdot
        cols["tau"][i] = tick.tau
        cols["palm_target"][i, 0] = tick.targets.position["left"]
        cols["palm_target"][i, 1] = tick.targets.position["right"]
        cols["palm_model"][i] = ctrl.robot.palm_positions()  # rows left, right
        cols["com_target"][i] = ctrl.com_target
        cols["com_reference_x"][i] = ctrl.com_reference_x
        cols["com_desired"][i] = ctrl.com_desired
        cols["com"][i] = ctrl.robot.com
        cols["com_velocity"][i] = ctrl.robot.com_velocity
        cols["x_obj"][i] = ctrl.x_obj
        cols["z_obj"][i] = ctrl.z_obj
        cols["mass_estimate"][i] = ctrl.mass_estimate
        if ctrl.load_estimator is not None:
            cols["load_mass_estimate"][i] = ctrl.load_estimator.estimate
            cols["load_com_estimate"][i] = ctrl.load_estimator.com
        cols["palm_force_z"][i] = ctrl.palm_force_z
        cols["squeeze"][i] = ctrl.squeeze
        wrench = tick.wrench
        cols["ft"][i] = wrench
        sequence = getattr(robot, "wrench_sequence", None)  # as the safety layer read it this tick
        cols["ft_sequence"][i] = -1 if sequence is None else sequence
        cols["grip"][i] = -1 if tick.grip is None else int(tick.grip)
        if supervisor is not None:
            cols["safety_mode"][i] = supervisor.mode
            cols["fault_count"][i] = supervisor.fault_count
        return i
