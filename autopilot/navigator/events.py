"""What the navigator tells the ground station, as value objects.

The MAVLink side maps each one to a message: :class:`ModeChanged` to a
HEARTBEAT/CURRENT_MODE sent now, :class:`MissionItemReached` to
MISSION_ITEM_REACHED, :class:`MissionCurrentChanged` to MISSION_CURRENT,
:class:`LandedStateChanged` to EXTENDED_SYS_STATE, :class:`StatusText` to
STATUSTEXT. :class:`MissionFinished` marks the end of a mission (also visible
as ``mission_state`` COMPLETE in the MissionCurrentChanged that comes with it).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from .modes import FlightMode

# MAV_SEVERITY values
SEVERITY_EMERGENCY, SEVERITY_CRITICAL, SEVERITY_WARNING, SEVERITY_NOTICE, SEVERITY_INFO = 0, 2, 4, 5, 6


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


class MissionState(enum.IntEnum):
    """MISSION_STATE (MISSION_CURRENT.mission_state)."""

    UNKNOWN = 0
    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


@dataclass(frozen=True, slots=True)
class ModeChanged:
    mode: FlightMode


@dataclass(frozen=True, slots=True)
class MissionItemReached:
    seq: int


@dataclass(frozen=True, slots=True)
class MissionCurrentChanged:
    seq: int
    total: int
    mission_state: MissionState


@dataclass(frozen=True, slots=True)
class MissionFinished:
    pass


@dataclass(frozen=True, slots=True)
class LandedStateChanged:
    landed_state: LandedState


@dataclass(frozen=True, slots=True)
class StatusText:
    severity: int       # MAV_SEVERITY
    text: str


NavEvent = ModeChanged | MissionItemReached | MissionCurrentChanged | MissionFinished | \
    LandedStateChanged | StatusText
