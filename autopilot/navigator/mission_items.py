"""Mission items as the vehicle stores them, and their validation.

One :class:`MissionItem` per MISSION_ITEM_INT, fields as on the wire (x and y
in degE7 for global frames, metres for local ones). :func:`validate` gives the
MAV_MISSION_RESULT that refuses an item, or None when it can be flown (or
skipped: camera and gimbal items are accepted and skipped in flight).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

# MAV_CMD values
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH = 16, 17, 19, 20
NAV_LAND, NAV_TAKEOFF, NAV_DELAY = 21, 22, 93
DO_CHANGE_SPEED, DO_SET_HOME = 178, 179
NAV_COMMANDS = {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH, NAV_LAND,
                NAV_TAKEOFF, NAV_DELAY}
DO_COMMANDS = {DO_CHANGE_SPEED}
SKIPPED_COMMANDS = {
    206,            # DO_SET_CAM_TRIGG_DIST
    530, 531,       # SET_CAMERA_MODE, SET_CAMERA_ZOOM
    1000, 1001,     # DO_GIMBAL_MANAGER_PITCHYAW, DO_GIMBAL_MANAGER_CONFIGURE
    2000, 2001,     # IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE
    2500, 2501,     # VIDEO_START_CAPTURE, VIDEO_STOP_CAPTURE
    205,            # DO_MOUNT_CONTROL (deprecated, still sent by old planners)
    3000,           # DO_VTOL_TRANSITION (a quadrotor ignores it)
}
SUPPORTED_COMMANDS = NAV_COMMANDS | DO_COMMANDS | SKIPPED_COMMANDS

# MAV_FRAME values
FRAME_GLOBAL, FRAME_LOCAL_NED, FRAME_MISSION, FRAME_GLOBAL_RELATIVE_ALT = 0, 1, 2, 3
FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT = 5, 6
GLOBAL_FRAMES = {FRAME_GLOBAL, FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_INT, FRAME_GLOBAL_RELATIVE_ALT_INT}
RELATIVE_ALT_FRAMES = {FRAME_GLOBAL_RELATIVE_ALT, FRAME_GLOBAL_RELATIVE_ALT_INT}
SUPPORTED_FRAMES = GLOBAL_FRAMES | {FRAME_LOCAL_NED, FRAME_MISSION}

# MAV_MISSION_RESULT values
MISSION_ACCEPTED, MISSION_ERROR, MISSION_UNSUPPORTED_FRAME, MISSION_UNSUPPORTED = 0, 1, 2, 3
MISSION_NO_SPACE, MISSION_INVALID, MISSION_INVALID_PARAM1, MISSION_INVALID_PARAM2 = 4, 5, 6, 7
MISSION_INVALID_PARAM4, MISSION_INVALID_PARAM5_X, MISSION_INVALID_PARAM6_Y = 9, 10, 11
MISSION_INVALID_PARAM7, MISSION_INVALID_SEQUENCE, MISSION_DENIED = 12, 13, 14

MAX_ITEMS = 500


class Refusal(NamedTuple):
    """Why an uploaded list is refused: the MAV_MISSION_RESULT and a sentence for STATUSTEXT."""

    result: int
    reason: str


@dataclass(frozen=True, slots=True)
class MissionItem:
    seq: int
    frame: int
    command: int
    param1: float
    param2: float
    param3: float
    param4: float
    x: int | float          # degE7 (global frames) or m (local)
    y: int | float
    z: float                # m: AMSL, relative to home, or down-positive local
    autocontinue: bool = True

    @property
    def is_position(self) -> bool:
        return self.command in NAV_COMMANDS and self.command not in (NAV_RETURN_TO_LAUNCH, NAV_DELAY)


def validate(item: MissionItem) -> int | None:
    """The MAV_MISSION_RESULT refusing this item, or None if it is acceptable."""
    if item.command not in SUPPORTED_COMMANDS:
        return MISSION_UNSUPPORTED
    if item.frame not in SUPPORTED_FRAMES:
        return MISSION_UNSUPPORTED_FRAME
    if item.command in SKIPPED_COMMANDS or item.command in DO_COMMANDS:
        return None
    if item.command in (NAV_LOITER_TIME, NAV_DELAY) and not (math.isfinite(item.param1) and item.param1 >= 0):
        return MISSION_INVALID_PARAM1
    if item.is_position and item.command != NAV_LAND or item.command == NAV_LAND and (item.x or item.y):
        error = position_error(item)
        if error is not None:
            return error
    if item.is_position and item.command != NAV_LAND and not math.isfinite(item.z):
        return MISSION_INVALID_PARAM7
    return None


def position_error(item: MissionItem) -> int | None:
    """The MAV_MISSION_RESULT refusing the item's x, y: not finite, or (global frames) not a
    latitude and longitude in degE7; None if they are a position."""
    if not math.isfinite(float(item.x)):
        return MISSION_INVALID_PARAM5_X
    if not math.isfinite(float(item.y)):
        return MISSION_INVALID_PARAM6_Y
    if item.frame in GLOBAL_FRAMES:
        if not (-900_000_000 <= item.x <= 900_000_000 and -1_800_000_000 <= item.y <= 1_800_000_000):
            return MISSION_INVALID_PARAM5_X
    return None


def global_position_refusal(i: int, item: MissionItem) -> Refusal | None:
    """Why item ``i`` of a fence or rally list is not a global position, or None."""
    if item.frame not in GLOBAL_FRAMES:
        return Refusal(MISSION_UNSUPPORTED_FRAME, f"item {i}: frame {item.frame} is not a global frame")
    error = position_error(item)
    if error is not None:
        return Refusal(error, f"item {i}: coordinates are not a latitude and longitude")
    return None
