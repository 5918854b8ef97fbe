"""Flight mode names as the ground tools show them: PX4's (QGroundControl's) names.

The vehicle's HEARTBEAT carries PX4's packed custom_mode, named by
:func:`autopilot.navigator.modes.mode_name`; MAVSDK reports the same modes as its
``FlightMode`` enum, mapped here to the same names, so `status`, `fly`, `monitor`,
`offboard` and QGroundControl all say "Hold", "Position", "Return", ...
"""

from __future__ import annotations

from autopilot.navigator.modes import mode_name  # noqa: F401 (re-exported for the tools)

MAVSDK_MODE_NAMES = {
    "READY": "Ready", "TAKEOFF": "Takeoff", "HOLD": "Hold", "MISSION": "Mission",
    "RETURN_TO_LAUNCH": "Return", "LAND": "Land", "OFFBOARD": "Offboard", "FOLLOW_ME": "Follow Me",
    "MANUAL": "Manual", "ALTCTL": "Altitude", "POSCTL": "Position", "ACRO": "Acro",
    "STABILIZED": "Stabilized", "RATTITUDE": "Rattitude",
}


def mavsdk_mode_name(flight_mode) -> str:
    """PX4's name of a MAVSDK ``FlightMode`` (its enum name when PX4 has none)."""
    name = getattr(flight_mode, "name", str(flight_mode))
    return MAVSDK_MODE_NAMES.get(name, name)
