"""The vehicle's geofence: the uploaded areas plus PX4's distance limits from home.

A breach is judged on the **current** position, as PX4 does by default: PX4's predictive
trigger (GF_PREDICT) has been off by default since v1.14 and was removed later (PX4 #21657,
#27465), so there is no GF_PREDICT here. Like PX4's ``Geofence::checkPointAgainstAllGeofences``,
the position breaches when it is GF_MAX_HOR_DIST or more from home horizontally,
GF_MAX_VER_DIST or more above home (0 disables either), or not allowed by the uploaded areas
(:func:`~.fence.outside_reason`). With GF_ACTION 0 (none) nothing is checked, as in PX4.
What a breach makes the vehicle do (GF_ACTION) is the commander's business.

An uploaded fence must contain home, and, while flying with GF_ACTION other than none, the
vehicle's position (PX4's load-time checks). PX4 then accepts the upload and silently drops
the offending areas (with a critical message); this vehicle refuses the whole upload instead
(MAV_MISSION_DENIED and the STATUSTEXT "Geofence refused: doesn't contain Home position",
PX4's words), because a fence that is stored but not enforced is
worse than none.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from mavkit.geo import PX4_SITL_HOME

from ..navigator.events import SEVERITY_CRITICAL, SEVERITY_INFO, StatusText
from ..navigator.mission_items import MissionItem
from .fence import Area, fence_areas, fence_error, outside_reason

GF_ACTION_NONE, GF_ACTION_WARNING, GF_ACTION_HOLD = 0, 1, 2
GF_ACTION_RETURN, GF_ACTION_TERMINATE, GF_ACTION_LAND = 3, 4, 5


@dataclass(frozen=True, slots=True)
class GeofenceConfig:
    """Field names are the targets of the GF_* parameters."""

    gf_action: int = GF_ACTION_HOLD         # GF_ACTION (PX4's default since v1.14)
    max_hor_dist_m: float = 0.0             # GF_MAX_HOR_DIST, from home; 0: off
    max_ver_dist_m: float = 0.0             # GF_MAX_VER_DIST, above home; 0: off


class Geofence:
    """The stored fence items, their areas and the breach verdict. Pure: positions come in
    as local NED (m) from the origin the fence was converted with."""

    def __init__(self, config: GeofenceConfig = GeofenceConfig(),
                 origin: tuple[float, float, float] = PX4_SITL_HOME):
        self.config = config
        self.origin = tuple(float(v) for v in origin)
        self.items: list[MissionItem] = []
        self.areas: tuple[Area, ...] = ()
        self._breached = False          # the verdict last reported by check()

    def configure(self, config: GeofenceConfig) -> None:
        self.config = config

    def reset(self) -> None:
        """No fence and no breach (a vehicle reset); the configuration stays."""
        self.items, self.areas = [], ()
        self._breached = False

    def set_items(self, items: Sequence[MissionItem], home_ned_m,
                  position_ned_m=None) -> str | None:
        """Store a complete fence ([] clears it), or return why not (nothing changes).

        ``position_ned_m``: the vehicle's position when it is flying (None on the ground).
        """
        error = fence_error(items)
        if error is not None:
            return error.reason
        areas = fence_areas(items, self.origin)
        if outside_reason(areas, _ne(home_ned_m)) is not None:
            return "doesn't contain Home position"
        if (position_ned_m is not None and self.config.gf_action != GF_ACTION_NONE
                and outside_reason(areas, _ne(position_ned_m)) is not None):
            return "doesn't contain current vehicle position"
        self.items, self.areas = list(items), areas
        return None

    def breach(self, position_ned_m, home_ned_m) -> str | None:
        """Why the position breaches the fence now, or None (always None with GF_ACTION 0)."""
        c = self.config
        if c.gf_action == GF_ACTION_NONE:
            return None
        horizontal = math.hypot(float(position_ned_m[0] - home_ned_m[0]),
                                float(position_ned_m[1] - home_ned_m[1]))
        if c.max_hor_dist_m > 0.0 and horizontal >= c.max_hor_dist_m:
            return f"{horizontal:.1f} m from home, GF_MAX_HOR_DIST is {c.max_hor_dist_m:g} m"
        height = float(home_ned_m[2] - position_ned_m[2])
        if c.max_ver_dist_m > 0.0 and height >= c.max_ver_dist_m:
            return f"{height:.1f} m above home, GF_MAX_VER_DIST is {c.max_ver_dist_m:g} m"
        return outside_reason(self.areas, _ne(position_ned_m))

    def check(self, position_ned_m, home_ned_m) -> tuple[str | None, StatusText | None]:
        """:meth:`breach`, and the text to send when a breach starts (CRITICAL) or ends."""
        reason = self.breach(position_ned_m, home_ned_m)
        news = None
        if (reason is not None) != self._breached:
            self._breached = reason is not None
            news = (StatusText(SEVERITY_CRITICAL, f"Geofence breached: {reason}") if reason
                    else StatusText(SEVERITY_INFO, "Geofence: inside again"))
        return reason, news


def _ne(ned_m) -> tuple[float, float]:
    return float(ned_m[0]), float(ned_m[1])
