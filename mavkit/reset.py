"""The reset without restart, shared by both ends of the HIL link.

MAV_CMD_SECTORPILOT_RESET (the sectorpilot dialect's MAV_CMD entry, sent as COMMAND_LONG)
puts a disarmed vehicle back at rest on the ground at a pose: param1 north, param2 east,
param3 down (m, the local NED frame of the vehicle's origin, ``--home``), param4 yaw (deg,
clockwise from north); NaN means 0. The ground station sends it to the autopilot, which
forwards it on the HIL link to the simulator (docs/hil-link.md, *Reset*; docs/sitl.md).
"""

from __future__ import annotations

import math
from typing import NamedTuple

__all__ = ["MAV_CMD_SECTORPILOT_RESET", "MAX_RESET_DISTANCE_M", "ResetPose", "reset_pose"]

MAV_CMD_SECTORPILOT_RESET = 62000
"""The command's id (message ids and command ids are separate spaces; the dialect reserves
62000-62099 in both). ``autopilot/mavlink/message_definitions/sectorpilot.xml`` defines it;
a test checks that the two agree."""

MAX_RESET_DISTANCE_M = 100_000.0
"""The farthest horizontal reset from the origin (the flat-earth frame is not meant for more)."""


class ResetPose(NamedTuple):
    north_m: float
    east_m: float
    down_m: float
    yaw_rad: float


def reset_pose(param1: float, param2: float, param3: float, param4: float) -> ResetPose | str:
    """The pose of the command's parameters, or why it is refused (a STATUSTEXT's text).

    The simulator's ground is flat at down = 0, so down must be 0 (a vehicle at rest on
    the ground); NaN is 0 for every parameter."""
    values = [0.0 if math.isnan(v) else float(v) for v in (param1, param2, param3, param4)]
    north, east, down, yaw_deg = values
    if not all(map(math.isfinite, values)):
        return "Reset denied: infinite pose"
    if math.hypot(north, east) > MAX_RESET_DISTANCE_M:
        return f"Reset denied: {math.hypot(north, east):.0f} m from the origin (at most {MAX_RESET_DISTANCE_M:.0f} m)"
    if down != 0.0:
        return f"Reset denied: down {down:g} m, the vehicle resets on the ground (down 0)"
    return ResetPose(north, east, 0.0, math.radians(yaw_deg))
