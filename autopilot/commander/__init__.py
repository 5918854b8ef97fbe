"""The commander: failsafes, arming checks and failure injection, with PX4's parameters.

Pure (no sockets, no clock): the simulation time comes in with each step.

``commander``     :class:`Commander`: the monitors, the condition flags, the mode to fly
``framework``     PX4's FailsafeBase: action selection, COM_FAIL_ACT_T, user takeover
``failsafe``      PX4's Failsafe: which condition asks for which action
``actions``       the actions, causes, clear conditions; parameter value -> action
``requirements``  what each mode needs to run (the fallback chain, arming checks)
``monitors``      GCS heartbeat, battery, persistence timers, the sector watch
``failures``      MAV_CMD_INJECT_FAILURE: SYS_FAILURE_EN, the failures in force
``config``        :class:`CommanderConfig`, built from the parameter table
"""

from .actions import Action, Cause
from .commander import Commander
from .config import CommanderConfig
from .failures import Failure, InjectedFailures, Verdict
from .monitors import BatteryReading

__all__ = ["Action", "BatteryReading", "Cause", "Commander", "CommanderConfig", "Failure",
           "InjectedFailures", "Verdict"]
