"""The navigator: flight modes and what each one asks of the controller.

Pure, like ``autopilot.core``: no sockets and no clock. It turns commands
(take off, land, return, hold, reposition, missions, offboard setpoints) and
sticks (the manual modes, :mod:`.manual`) into the setpoint of each control
step: a position (or position-rate) setpoint goes through the paper's setpoint
conditioning like any other; velocity, altitude, attitude and rate setpoints
start further down the loops (docs/control-law.md).
"""

from .config import NavigatorConfig
from .events import (LandedState, LandedStateChanged, MissionCurrentChanged, MissionFinished,
                     MissionItemReached, MissionState, ModeChanged, NavEvent, StatusText)
from .modes import (MODES, FlightMode, ModeInfo, mode_from_custom_mode, mode_from_px4,
                    mode_from_standard, px4_custom_mode, standard_mode)
from .navigator import NavOutput, Navigator
from .offboard import OffboardSetpoint

__all__ = [
    "MODES", "FlightMode", "LandedState", "LandedStateChanged", "MissionCurrentChanged",
    "MissionFinished", "MissionItemReached", "MissionState", "ModeChanged", "ModeInfo",
    "NavEvent", "NavOutput", "Navigator", "NavigatorConfig", "OffboardSetpoint", "StatusText",
    "mode_from_custom_mode", "mode_from_px4", "mode_from_standard", "px4_custom_mode",
    "standard_mode",
]
