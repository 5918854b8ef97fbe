"""Mission items as the vehicle stores them, and their validation.

One :class:`MissionItem` per MISSION_ITEM_INT, fields as on the wire (x and y
in degE7 for global frames, metres for local ones). :func:`validate` gives the
MAV_MISSION_RESULT that refuses an item, or None when it can be flown (or
skipped: camera, gimbal, ROI and payload items are accepted and skipped in
flight); :func:`mission_refusal` checks a complete list (DO_JUMP targets).

The commands accepted are the multicopter subset of PX4's: what
``MavlinkMissionManager::parse_mavlink_mission_item`` parses and
``FeasibilityChecker::checkMissionItemValidity`` lets fly (PX4 accepts
CONDITION_DELAY, CONDITION_DISTANCE and DO_SET_SERVO at upload and then refuses
the mission as infeasible; here they are refused at upload, MAV_MISSION_UNSUPPORTED).
PX4's only parameter check at upload is DO_SET_ROI / NAV_ROI param1 (the ROI mode:
MAV_MISSION_INVALID_PARAM1); every other parameter it ignores is accepted here too
(NAV_WAYPOINT param3, NAV_RETURN_TO_LAUNCH's, NAV_DELAY's time-of-day params 2-4,
NAV_TAKEOFF param2...). Two deliberate refusals PX4 does not make, where PX4 would fly
nonsense: a non-finite NAV_DELAY / NAV_LOITER_TIME time (PX4 then waits forever) and a
DO_JUMP whose target is not an item of the mission or whose repeat count is negative
or not finite (MAV_MISSION_INVALID_PARAM1 / PARAM2). A negative time is no wait, as in PX4.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple, Sequence

# MAV_CMD values
NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH = 16, 17, 19, 20
NAV_LAND, NAV_TAKEOFF, NAV_LOITER_TO_ALT, NAV_DELAY = 21, 22, 31, 93
NAV_ROI, DO_JUMP, DO_CHANGE_SPEED, DO_SET_HOME, DO_SET_ROI = 80, 177, 178, 179, 201
NAV_COMMANDS = {NAV_WAYPOINT, NAV_LOITER_UNLIM, NAV_LOITER_TIME, NAV_RETURN_TO_LAUNCH, NAV_LAND,
                NAV_TAKEOFF, NAV_LOITER_TO_ALT, NAV_DELAY}
DO_COMMANDS = {DO_CHANGE_SPEED, DO_JUMP, DO_SET_HOME}
SKIPPED_COMMANDS = {
    206,            # DO_SET_CAM_TRIGG_DIST
    214,            # DO_SET_CAM_TRIGG_INTERVAL
    2003,           # DO_TRIGGER_CONTROL
    203,            # DO_DIGICAM_CONTROL
    260,            # OBLIQUE_SURVEY
    530, 531,       # SET_CAMERA_MODE, SET_CAMERA_ZOOM
    532, 534,       # SET_CAMERA_FOCUS, SET_CAMERA_SOURCE
    1000, 1001,     # DO_GIMBAL_MANAGER_PITCHYAW, DO_GIMBAL_MANAGER_CONFIGURE
    2000, 2001,     # IMAGE_START_CAPTURE, IMAGE_STOP_CAPTURE
    2500, 2501,     # VIDEO_START_CAPTURE, VIDEO_STOP_CAPTURE
    200,            # DO_CONTROL_VIDEO
    204, 205,       # DO_MOUNT_CONFIGURE, DO_MOUNT_CONTROL (deprecated, still sent by old planners)
    NAV_ROI, DO_SET_ROI,   # ROI: no gimbal, and the vehicle keeps its yaw (MIS_MNT_YAW_CTL 0 not modelled)
    195, 196, 197,  # DO_SET_ROI_LOCATION, DO_SET_ROI_WPNEXT_OFFSET, DO_SET_ROI_NONE
    189,            # DO_LAND_START (a marker; RETURN's mission landing is the first NAV_LAND)
    187, 211, 42600,    # DO_SET_ACTUATOR, DO_GRIPPER, DO_WINCH (no payload)
    4501,           # CONDITION_GATE (a pass-through point: nothing to do on a multicopter path)
    3000,           # DO_VTOL_TRANSITION (a quadrotor ignores it)
}
SUPPORTED_COMMANDS = NAV_COMMANDS | DO_COMMANDS | SKIPPED_COMMANDS
MAX_JUMP_ITERATION = 10
"""PX4's MissionBase::MAX_JUMP_ITERATION: jumps followed in a row before giving up."""

ROI_NONE, ROI_WPNEXT, ROI_WPINDEX, ROI_LOCATION = 0, 1, 2, 3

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
    if item.command in (NAV_ROI, DO_SET_ROI):
        modes = (ROI_NONE, ROI_WPNEXT, ROI_WPINDEX) if item.frame == FRAME_MISSION else (ROI_NONE, ROI_LOCATION)
        return None if item.param1 in modes else MISSION_INVALID_PARAM1
    if item.command == DO_JUMP:
        if not (math.isfinite(item.param1) and item.param1 >= 0):
            return MISSION_INVALID_PARAM1
        return None if math.isfinite(item.param2) and item.param2 >= 0 else MISSION_INVALID_PARAM2
    if item.command in SKIPPED_COMMANDS or item.command in DO_COMMANDS:
        return None
    if item.command in (NAV_LOITER_TIME, NAV_DELAY) and not math.isfinite(item.param1):
        return MISSION_INVALID_PARAM1
    if item.is_position and item.command != NAV_LAND or item.command == NAV_LAND and (item.x or item.y):
        error = position_error(item)
        if error is not None:
            return error
    if item.is_position and item.command != NAV_LAND and not math.isfinite(item.z):
        return MISSION_INVALID_PARAM7
    return None


def mission_refusal(items: Sequence[MissionItem]) -> Refusal | None:
    """Why a complete mission is refused (each item already valid), or None: a DO_JUMP whose
    target is not one of its items."""
    for i, item in enumerate(items):
        if item.command == DO_JUMP and int(item.param1) >= len(items):
            return Refusal(MISSION_INVALID_PARAM1, f"item {i}: DO_JUMP to item {int(item.param1)}, "
                                                   f"the mission has {len(items)}")
    return None


def jump_target(item: MissionItem) -> tuple[int, int]:
    """A DO_JUMP's (target seq, repeat count), as PX4 reads them (truncated to integers)."""
    return int(item.param1), int(item.param2)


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
