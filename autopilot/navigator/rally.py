"""Rally points (MISSION_TYPE_RALLY): the safe points RETURN may fly to instead of home.

One NAV_RALLY_POINT (5100) item per point, in a global frame: x, y the latitude and
longitude (degE7), z its altitude (AMSL, or above home in the relative-altitude frames),
which PX4 takes as the altitude of the destination (RTL_RETURN_ALT and RTL_DESCEND_ALT are
above it). Anything else in a rally list is refused as PX4's parser does: another command
MAV_MISSION_UNSUPPORTED, another frame MAV_MISSION_UNSUPPORTED_FRAME; and coordinates that
are not a position INVALID_PARAM5_X/PARAM6_Y/PARAM7.
"""

from __future__ import annotations

import math
from typing import Sequence

from .mission_items import (MISSION_INVALID_PARAM7, MISSION_UNSUPPORTED, MissionItem, Refusal,
                            global_position_refusal)

RALLY_POINT = 5100
MAX_RALLY_ITEMS = 32
"""Rally points the vehicle stores (PX4's dataman: DM_KEY_SAFE_POINTS_MAX)."""


def rally_error(items: Sequence[MissionItem], complete: bool = True) -> Refusal | None:
    """Why ``items`` are not a valid rally list, or None (``complete`` is accepted for the
    same signature as the fence check; every item stands on its own)."""
    for i, item in enumerate(items):
        if item.command != RALLY_POINT:
            return Refusal(MISSION_UNSUPPORTED, f"item {i}: command {item.command} is not a rally point")
        refusal = global_position_refusal(i, item)
        if refusal is not None:
            return refusal
        if not math.isfinite(item.z):
            return Refusal(MISSION_INVALID_PARAM7, f"item {i}: altitude {item.z!r} is not finite")
    return None
