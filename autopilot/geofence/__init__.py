"""Geofences: the areas uploaded with MISSION_TYPE_FENCE and PX4's GF_* limits (pure).

:mod:`.fence` validates fence item lists and turns them into areas (:mod:`.geometry`);
:class:`~.geofence.Geofence` stores them and judges whether a position breaches the fence.
The MAVLink transfer is ``autopilot/mavlink/mission_protocol.py``; what a breach makes the
vehicle do (GF_ACTION) is decided by the commander.
"""

from .fence import (CIRCLE_EXCLUSION, CIRCLE_INCLUSION, FENCE_COMMANDS, FENCE_RETURN_POINT,
                    MAX_FENCE_ITEMS, POLYGON_EXCLUSION, POLYGON_INCLUSION, Area,
                    fence_areas, fence_error, outside_reason)
from .geofence import (GF_ACTION_HOLD, GF_ACTION_LAND, GF_ACTION_NONE, GF_ACTION_RETURN,
                       GF_ACTION_TERMINATE, GF_ACTION_WARNING, Geofence, GeofenceConfig)

__all__ = [
    "CIRCLE_EXCLUSION", "CIRCLE_INCLUSION", "FENCE_COMMANDS", "FENCE_RETURN_POINT",
    "GF_ACTION_HOLD", "GF_ACTION_LAND", "GF_ACTION_NONE", "GF_ACTION_RETURN",
    "GF_ACTION_TERMINATE", "GF_ACTION_WARNING", "MAX_FENCE_ITEMS", "POLYGON_EXCLUSION",
    "POLYGON_INCLUSION", "Area", "Geofence", "GeofenceConfig", "fence_areas",
    "fence_error", "outside_reason",
]
