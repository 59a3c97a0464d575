"""The control loop: sequencer targets, sensors in, eq. 8 torques out, one tick at a time.

The loop only talks to a :class:`~heavylift.core.robot_interface.RobotInterface`, so the code path is
the same for the simulator, a replayed log and a hardware driver.
"""

from __future__ import annotations

import math
import time
from typing import Any, Callable, Protocol

import numpy as np
from numpy.typing import NDArray

from heavylift.core.control.protocol import Controller
from heavylift.core.control.whole_body import HandTargets
from heavylift.core.robot_interface import RobotInterface, send_grip
from heavylift.io.runlog import RunLog
from heavylift.core.planning.sequencer import TaskSequencer, minimum_jerk
from heavylift.core.recorder import LogRecorder, Tick

#: Optional hook between the controller and the actuators: (time [s], q, qdot, wrench, tau) →
#: the torques to send. (The safety layer has hooks of its own: :class:`Supervisor`.)
TorqueFilter = Callable[[float, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]],
                        NDArray[np.float64]]


class Supervisor(Protocol):
    """The safety layer's hooks in a tick (:class:`heavylift.core.safety.SafetyMonitor`)."""

    @property
    def mode(self) -> int:
        """The safety mode, logged in the 'safety_mode' channel."""
        ...

    @property
    def fault_count(self) -> int:
        """Faults so far, logged in the 'fault_count' channel."""
        ...

    def screen(self, tick: int, t: float, robot: Any, q: NDArray[np.float64], qdot: NDArray[np.float64],
               wrench: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The readings the controller may use."""
        ...

    def command(self, tick: int, t: float, phase: str, targets: HandTargets, epsilon: float) -> tuple[str, float]:
        """Targets (in place), the phase label and ε."""
        ...

    def torques(self, tick: int, t: float, q: NDArray[np.float64], qdot: NDArray[np.float64],
                tau: NDArray[np.float64]) -> NDArray[np.float64]:
        """The torques to send [N·m]."""
        ...

    def plan_time(self, t: float) -> float:
        """The plan (sequencer) time of the tick at time ``t`` [s] (``t`` unless the task was slowed)."""
        ...

    @property
    def plan_rate(self) -> float:
        """Rate of the plan clock this tick [-]: the palm target velocities are scaled by it."""
        ...


class ControlLoop:
    """Runs the controller against a robot and logs what the controller saw and did.

    Args:
        controller: the controller (:class:`heavylift.core.control.protocol.Controller`: eq. 8, the QP, ...).
        sequencer: palm targets against time.
        log: where every tick goes (controller-side channels).
        sensor_height: height of the base F/T sensor above the floor [m], for the measured ZMP.
        tare_s: time at the start spent capturing the F/T bias while nothing is held [s].
        feedforward_start_s: time from which ε of eq. 8 ramps in [s] (``inf``: never).
        feedforward_ramp_s: duration of that ramp [s].
        torque_filter: optional hook applied to the torques before they are sent.
        supervisor: optional safety layer (:class:`heavylift.core.safety.SafetyMonitor`): it screens
            the readings before the controller uses them, may hold or replace the targets and ε,
            and checks and limits the torques. The log keeps the raw readings.
    """

    def __init__(
        self,
        controller: Controller,
        sequencer: TaskSequencer,
        log: RunLog,
        sensor_height: float,
        tare_s: float,
        feedforward_start_s: float = math.inf,
        feedforward_ramp_s: float = 1.0,
        torque_filter: TorqueFilter | None = None,
        supervisor: Supervisor | None = None,
    ) -> None:
        self.controller = controller
        self.sequencer = sequencer
        self.log = log
        self.sensor_height = sensor_height
        self.feedforward_start_s = feedforward_start_s
        self.feedforward_ramp_s = feedforward_ramp_s
        self.torque_filter = torque_filter
        self.supervisor = supervisor
        self._dt = controller.dt
        self._tare = np.zeros(int(round(tare_s / self._dt)))
        #: the tick's observer: writes every tick into ``log`` (:class:`heavylift.core.recorder.LogRecorder`)
        self.recorder = LogRecorder(log, sensor_height)
        self._targets = HandTargets(rotation=sequencer.rotation)
        self._tare_vz0 = 0.0
        self._grip_sent: bool | None = None
        self.tick = 0
        #: wall time of each ``controller.step`` call [µs] (issue 18's controller tick; not logged)
        self.controller_step_us: list[float] = []

    def epsilon(self, t: float) -> float:
        """ε of eq. 8 at time ``t`` [s]: 0, then a minimum-jerk ramp to 1."""
        if t < self.feedforward_start_s:
            return 0.0
        if self.feedforward_ramp_s <= 0:
            return 1.0
        return minimum_jerk((t - self.feedforward_start_s) / self.feedforward_ramp_s)[0]

    def _apply_tare(self) -> None:
        """Capture the F/T bias from the window's mean F_z, minus the robot's own momentum change.

        Over a window of length T the sensor carries m·g plus m·Δż_com/T (momentum theorem), so
        a robot still settling into its first posture does not pollute the bias.
        """
        robot = self.controller.robot
        span = len(self._tare) * self._dt
        momentum = robot.mass * (float(robot.com_velocity[2]) - self._tare_vz0) / span
        self.controller.estimator.tare(self._tare - momentum)
        if self.controller.load_estimator is not None:  # its own window: the whole wrench, its own momenta
            self.controller.load_estimator.finish_tare()

    def finish(self) -> None:
        """End of a run: the log's channels derived from others (:meth:`LogRecorder.finish`)."""
        self.recorder.finish()

    def step(self, robot: RobotInterface, t: float) -> int:
        """One tick at time ``t`` [s]: read sensors, compute and send torques; returns the log row."""
        k = self.tick
        supervisor = self.supervisor
        # the plan's own clock: behind t while the safety layer slows or pauses the task
        tp = supervisor.plan_time(t) if supervisor is not None else t
        phase, pos_d, vel_d = self.sequencer.sample(tp)
        if supervisor is not None and supervisor.plan_rate != 1.0:
            rate = supervisor.plan_rate
            for side in vel_d:
                vel_d[side] *= rate
        self._targets.position, self._targets.velocity = pos_d, vel_d
        q, qdot = robot.read_encoders()
        wrench = robot.read_wrench()
        ctrl = self.controller
        q_use, qdot_use, wrench_use, epsilon = q, qdot, wrench, self.epsilon(tp)
        if supervisor is not None:
            q_use, qdot_use, wrench_use = supervisor.screen(k, t, robot, q, qdot, wrench)
            phase, epsilon = supervisor.command(k, t, phase, self._targets, epsilon)
        n_tare = len(self._tare)
        if k < n_tare:
            self._tare[k] = wrench_use[2]
            if k == 0 and ctrl.load_estimator is not None:
                ctrl.load_estimator.start_tare()
        elif k == n_tare and n_tare > 0:
            self._apply_tare()
        ctrl.ft_wrench = wrench_use  # the whole base wrench, for controllers that use more than F_z (QP)
        start = time.perf_counter()
        tau = ctrl.step(q_use, qdot_use, wrench_use[2], self._targets, epsilon)
        self.controller_step_us.append((time.perf_counter() - start) * 1e6)
        if supervisor is not None:
            tau = supervisor.torques(k, t, q_use, qdot_use, tau)
        if k == 0:
            self._tare_vz0 = float(ctrl.robot.com_velocity[2])
        if self.torque_filter is not None:
            tau = self.torque_filter(t, q, qdot, wrench, tau)
        robot.write_torques(tau)
        grip = self.sequencer.grip_command(tp)
        if grip is not None and grip != self._grip_sent:  # the gripper, on a change of command only
            send_grip(robot, grip)
            self._grip_sent = grip

        i = self.recorder.record(Tick(t, tp, phase, q, qdot, tau, wrench, grip, self._targets), robot, ctrl, supervisor)
        self.tick += 1
        return i
