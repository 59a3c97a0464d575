"""The safety layer between the controller and the actuators: checks, limits, a safe state, aborts.

:class:`~heavylift.core.safety.monitor.SafetyMonitor` sits in the control loop
(:mod:`heavylift.core.loop`) at three points of every tick and sees only what the controller sees
(encoders, the base F/T wrench, its own model): sensors in (:mod:`.screens`), targets, torques
out. Any fault switches to the safe state (:class:`SafetyMode`); an infeasible lift or a slip
(:mod:`.guards`) starts a careful abort. Modes, settings and records live in :mod:`.modes`.
"""

from heavylift.core.safety.guards import BalanceGuard, SlipDetector
from heavylift.core.safety.modes import (
                                         ABORTING,
                                         FAULT_KINDS,
                                         LOAD_PHASES,
                                         MODE_NAMES,
                                         NORMAL,
                                         SAFE,
                                         SAFE_PHASE,
                                         FaultRecord,
                                         SafetyMode,
                                         SafetyOutcome,
                                         SafetySettings,
)
from heavylift.core.safety.monitor import SafetyMonitor
from heavylift.core.safety.screens import SensorScreens

__all__ = ["ABORTING", "FAULT_KINDS", "LOAD_PHASES", "MODE_NAMES", "NORMAL", "SAFE", "SAFE_PHASE", "BalanceGuard",
           "FaultRecord", "SafetyMode", "SafetyMonitor", "SafetyOutcome", "SafetySettings", "SensorScreens",
           "SlipDetector"]
