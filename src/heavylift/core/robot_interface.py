"""The boundary between the controller and a robot: what a hardware driver implements.

The control loop (:mod:`heavylift.core.loop`) talks to a robot only through :class:`RobotInterface`:
it reads the joint encoders and the base F/T wrench, writes joint torques and waits for the next
control tick. :class:`heavylift.sim.plant.SimulatedRobot` implements it on the MuJoCo plant,
:class:`ReplayRobot` on a recorded log, and a real robot's driver implements it on hardware, so
the same loop runs unchanged against all three. A robot with grippers (the Table 2 experiment)
also implements :class:`GripperInterface`; the loop sends it the sequencer's open/close commands.

A minimal driver (see ``examples/minimal_driver.py``)::

    class MyRobot:
        control_period = 0.001
        def read_encoders(self):        # (q [rad], qdot [rad/s]), paper joint order
            ...
        def read_wrench(self):          # base F/T: (F_x, F_y, F_z [N], M_x, M_y, M_z [N·m])
            ...
        def write_torques(self, tau):   # [N·m], paper joint order, already saturated
            ...
        def wait_for_next_tick(self):   # block until the next period; return the time [s]
            ...
        def write_grip(self, closed):   # optional (GripperInterface): close or open both grippers
            ...
        wrench_sequence = 0             # optional: the F/T sensor's sample counter; a driver with no
                                        # new sample re-delivers the last one and leaves it unchanged,
                                        # which the safety layer (heavylift.core.safety) reads as a dropout
        def read_imu(self):             # optional (ImuInterface): the pelvis IMU, an ImuReading
            ...

A robot with active legs also implements :class:`ImuInterface`: its floating base's pose is
estimated from the IMU and the leg kinematics (:mod:`heavylift.core.estimation.base_pose`), never
read from a simulator's state.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from heavylift.core.estimation.imu import ImuReading
from heavylift.exceptions import HeavyliftError

__all__ = ["GripperInterface", "ImuInterface", "ImuReading", "ReplayRobot", "RobotInterface", "send_grip"]


@runtime_checkable
class RobotInterface(Protocol):
    """What the control loop needs from a robot, simulated or real."""

    #: Control period [s].
    control_period: float

    def read_encoders(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Joint positions [rad] and velocities [rad/s], in the paper's order [left 8, right 8, trunk 3]."""
        ...

    def read_wrench(self) -> NDArray[np.float64]:
        """The base F/T sensor: force on the robot [N] then torque [N·m], sensor frame."""
        ...

    def write_torques(self, tau: NDArray[np.float64]) -> None:
        """Command joint torques [N·m], paper order."""
        ...

    def wait_for_next_tick(self) -> float:
        """Let one control period pass (step the plant, or block on a real clock); return the time [s]."""
        ...


@runtime_checkable
class ImuInterface(Protocol):
    """What the control loop needs from a robot's pelvis IMU (robots with active legs)."""

    def read_imu(self) -> ImuReading:
        """The latest IMU sample (:class:`ImuReading`)."""
        ...


@runtime_checkable
class GripperInterface(Protocol):
    """What the control loop needs from a robot's grippers (only scenarios with ``grip`` commands)."""

    def write_grip(self, closed: bool) -> None:
        """Command both grippers closed (True) or open (False); returns at once, the fingers follow."""
        ...


def send_grip(robot: RobotInterface, closed: bool) -> None:
    """Send a gripper command, or say in one line that this robot cannot take one."""
    if not isinstance(robot, GripperInterface):
        raise HeavyliftError(f"the task list commands the gripper, but {type(robot).__name__} has no "
                             "write_grip (GripperInterface)")
    robot.write_grip(closed)


class ReplayRobot:
    """A test driver that replays a recorded log's encoder and F/T readings.

    With the log's ``ft_sequence`` channel (the F/T sample counter as the loop read it) it also
    replays :attr:`wrench_sequence`, so the safety layer sees a recorded F/T dropout as it did
    live; a log without it (or a robot that had no counter, -1) gives ``None``: no counter.
    It ignores the physics of the torques it is sent (it records them in :attr:`torques`, and the
    gripper commands with their tick in :attr:`grips`), so it checks that a controller fed the
    same sensor stream computes the same commands.
    """

    def __init__(self, log: dict[str, NDArray[Any]], control_period: float = 0.001) -> None:
        for channel in ("q", "qdot", "ft"):
            if channel not in log:
                raise HeavyliftError(f"replay log lacks the '{channel}' channel")
        self.control_period = control_period
        self._q = np.asarray(log["q"], dtype=float)
        self._qdot = np.asarray(log["qdot"], dtype=float)
        self._ft = np.asarray(log["ft"], dtype=float)
        sequence = log.get("ft_sequence")
        self._sequence = None if sequence is None or np.any(np.asarray(sequence) < 0) else np.asarray(sequence)
        self._tick = 0
        self.torques: list[NDArray[np.float64]] = []
        self.grips: list[tuple[int, bool]] = []

    @property
    def ticks(self) -> int:
        return len(self._q)

    def read_encoders(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        return self._q[self._tick], self._qdot[self._tick]

    def read_wrench(self) -> NDArray[np.float64]:
        return self._ft[self._tick]

    @property
    def wrench_sequence(self) -> int | None:
        """The F/T sample counter logged at the current tick (None: the log has no counter)."""
        return None if self._sequence is None else int(self._sequence[self._tick])

    def write_torques(self, tau: NDArray[np.float64]) -> None:
        self.torques.append(np.array(tau, dtype=float))

    def write_grip(self, closed: bool) -> None:
        self.grips.append((self._tick, bool(closed)))

    def wait_for_next_tick(self) -> float:
        self._tick = min(self._tick + 1, len(self._q) - 1)
        return self._tick * self.control_period
