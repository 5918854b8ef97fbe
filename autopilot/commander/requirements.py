"""What each mode needs to run (PX4's ModeUtil/mode_requirements.cpp, rotary wing).

A mode can run when none of the state it needs is invalid: ``can_run(mode, invalid)``
with ``invalid`` a bitmask of the ``INVALID_*`` flags below, computed once per step by
the commander. The manual-control requirement of PX4's manual modes is handled by the
RC-loss failsafe, as in PX4 (``modeCanRun`` ignores it too).
"""

from __future__ import annotations

from ..navigator.modes import FlightMode

INVALID_ANGULAR_VELOCITY = 1 << 0
INVALID_ATTITUDE = 1 << 1
INVALID_LOCAL_POSITION = 1 << 2
INVALID_LOCAL_POSITION_RELAXED = 1 << 3
INVALID_GLOBAL_POSITION = 1 << 4
INVALID_LOCAL_ALTITUDE = 1 << 5
MISSION_MISSING = 1 << 6
OFFBOARD_SIGNAL_LOST = 1 << 7
HOME_POSITION_INVALID = 1 << 8

_ATT = INVALID_ANGULAR_VELOCITY | INVALID_ATTITUDE
_POSITION = INVALID_LOCAL_POSITION | INVALID_GLOBAL_POSITION

REQUIREMENTS: dict = {
    FlightMode.POSITION: _ATT | INVALID_LOCAL_ALTITUDE | INVALID_LOCAL_POSITION_RELAXED,
    FlightMode.ALTITUDE: _ATT | INVALID_LOCAL_ALTITUDE,
    FlightMode.STABILIZED: _ATT,
    FlightMode.HOLD: _ATT | _POSITION | INVALID_LOCAL_ALTITUDE,
    FlightMode.MISSION: _ATT | _POSITION | INVALID_LOCAL_ALTITUDE | MISSION_MISSING,
    FlightMode.RETURN: _ATT | _POSITION | INVALID_LOCAL_ALTITUDE | HOME_POSITION_INVALID,
    FlightMode.TAKEOFF: _ATT | INVALID_LOCAL_ALTITUDE | INVALID_LOCAL_POSITION,
    FlightMode.LAND: _ATT | INVALID_LOCAL_ALTITUDE | INVALID_LOCAL_POSITION_RELAXED,
    FlightMode.DESCEND: _ATT,
    FlightMode.OFFBOARD: _ATT | OFFBOARD_SIGNAL_LOST,
    FlightMode.TERMINATION: 0,
}
"""Per mode, the invalid flags that stop it (the mode_req_* bits of PX4)."""

PREVENTS_ARMING = frozenset({FlightMode.RETURN, FlightMode.LAND, FlightMode.DESCEND,
                             FlightMode.TERMINATION})
"""PX4's mode_req_prevent_arming: after a disarm the user's mode falls back from these."""

MESSAGES = (
    (INVALID_ANGULAR_VELOCITY, "Angular velocity not valid"),
    (INVALID_ATTITUDE, "No valid attitude estimate"),
    (INVALID_LOCAL_POSITION, "No valid local position estimate"),
    (INVALID_GLOBAL_POSITION, "No valid global position estimate"),
    (INVALID_LOCAL_ALTITUDE, "No valid altitude estimate"),
    (MISSION_MISSING, "No mission available"),
    (OFFBOARD_SIGNAL_LOST, "No offboard signal"),
    (HOME_POSITION_INVALID, "Home position not set"),
)
"""PX4's mode-check texts (HealthAndArmingChecks/checks/modeCheck.cpp), most basic first."""


def can_run(mode, invalid: int) -> bool:
    """FailsafeBase::modeCanRun."""
    return not REQUIREMENTS[mode] & invalid


def why_not(mode, invalid: int) -> str | None:
    """PX4's text for the first requirement of ``mode`` that fails, or None if it can run."""
    failing = REQUIREMENTS[mode] & invalid
    for bit, text in MESSAGES:
        if failing & bit:
            return text
    return "Mode not available" if failing else None
