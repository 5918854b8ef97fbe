"""Fence items (MISSION_TYPE_FENCE) as the vehicle checks and stores them, and the areas
they describe.

The items are MAVLink's (common.xml): NAV_FENCE_POLYGON_VERTEX_INCLUSION (5001) and
_EXCLUSION (5002), one item per vertex in order, each with param1 = the polygon's vertex
count; NAV_FENCE_CIRCLE_INCLUSION (5003) and _EXCLUSION (5004) with param1 = radius (m);
param2 of the inclusion items = the inclusion group; NAV_FENCE_RETURN_POINT (5000), stored
and downloaded but not flown to (rally points are, as MAVLink recommends). Fences are
horizontal areas; an item's altitude is not used.

:func:`fence_error` gives the MISSION_ACK result refusing a list (or a prefix of one, as an
upload arrives), with PX4's results where PX4 checks (a polygon with fewer than 3 vertices:
MAV_MISSION_ERROR; a command that is not a fence item: MAV_MISSION_UNSUPPORTED; a frame that
is not global: MAV_MISSION_UNSUPPORTED_FRAME) and the specific INVALID_PARAMn where PX4 does
not check (a vertex count that is not a number, vertex counts that disagree or a polygon cut
short: INVALID_PARAM1; a radius that is not finite and positive: INVALID_PARAM1; an inclusion
group that is not a non-negative integer: INVALID_PARAM2; coordinates that are not finite or
not a latitude/longitude: INVALID_PARAM5_X/PARAM6_Y).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from mavkit.geo import geodetic_to_ned

from ..navigator.mission_items import (MISSION_ERROR, MISSION_INVALID_PARAM1,
                                       MISSION_INVALID_PARAM2, MISSION_UNSUPPORTED, MissionItem,
                                       Refusal, global_position_refusal)
from .geometry import Point, inside_circle, inside_polygon

FENCE_RETURN_POINT = 5000
POLYGON_INCLUSION, POLYGON_EXCLUSION = 5001, 5002
CIRCLE_INCLUSION, CIRCLE_EXCLUSION = 5003, 5004
POLYGONS = (POLYGON_INCLUSION, POLYGON_EXCLUSION)
CIRCLES = (CIRCLE_INCLUSION, CIRCLE_EXCLUSION)
INCLUSIONS = (POLYGON_INCLUSION, CIRCLE_INCLUSION)
FENCE_COMMANDS = (FENCE_RETURN_POINT, *POLYGONS, *CIRCLES)

MAX_FENCE_ITEMS = 64
"""Fence items the vehicle stores (PX4's dataman: DM_KEY_FENCE_POINTS_MAX)."""


@dataclass(frozen=True, slots=True)
class Area:
    """One inclusion or exclusion polygon or circle, in local north/east metres."""

    command: int                    # one of POLYGONS or CIRCLES
    seq: int                        # its first item
    group: int                      # inclusion group (0 for exclusions)
    vertices_ne_m: tuple[Point, ...] = ()
    center_ne_m: Point = (0.0, 0.0)
    radius_m: float = 0.0

    @property
    def inclusion(self) -> bool:
        return self.command in INCLUSIONS

    def contains(self, point: Point) -> bool:
        if self.command in CIRCLES:
            return inside_circle(point, self.center_ne_m, self.radius_m)
        return inside_polygon(point, self.vertices_ne_m)

    def describe(self) -> str:
        kind = "inclusion" if self.inclusion else "exclusion"
        if self.command in CIRCLES:
            return f"{kind} circle (item {self.seq})"
        return f"{kind} polygon (items {self.seq}-{self.seq + len(self.vertices_ne_m) - 1})"


def _vertex_count(item: MissionItem) -> int | None:
    """param1 as PX4 reads it (rounded), None if it is not a finite number."""
    return int(math.floor(item.param1 + 0.5)) if math.isfinite(item.param1) else None


def _group(item: MissionItem) -> int | None:
    """The inclusion group (param2; 0 for exclusions, where it is reserved), None if it is
    not a non-negative integer."""
    if item.command not in INCLUSIONS:
        return 0
    g = item.param2
    return int(g) if math.isfinite(g) and g >= 0 and g == int(g) else None


def _item_error(i: int, item: MissionItem) -> Refusal | None:
    """What refuses one item on its own."""
    if item.command not in FENCE_COMMANDS:
        return Refusal(MISSION_UNSUPPORTED, f"item {i}: command {item.command} is not a fence item")
    refusal = global_position_refusal(i, item)
    if refusal is not None:
        return refusal
    if _group(item) is None:
        return Refusal(MISSION_INVALID_PARAM2, f"item {i}: inclusion group {item.param2!r} "
                          "is not a non-negative integer")
    if item.command in CIRCLES and not (math.isfinite(item.param1) and item.param1 > 0.0):
        return Refusal(MISSION_INVALID_PARAM1, f"item {i}: circle radius {item.param1!r} m "
                          "is not positive")
    return None


def fence_error(items: Sequence[MissionItem], complete: bool = True) -> Refusal | None:
    """Why ``items`` are not a valid fence, or None. ``complete=False`` checks a prefix of an
    upload in progress (a polygon may still be open at its end)."""
    polygon: tuple[int, int, int, int] | None = None       # (first, command, count, group)
    for i, item in enumerate(items):
        error = _item_error(i, item)
        if error is not None:
            return error
        count, group = _vertex_count(item), _group(item)
        if polygon is not None:
            first, command, n, g = polygon
            if (item.command, count, group) != (command, n, g):
                return Refusal(MISSION_INVALID_PARAM1, f"item {i}: the polygon of item {first} "
                                  f"has {n} vertices, only {i - first} given")
            if i == first + n - 1:
                polygon = None
        elif item.command in POLYGONS:
            if count is None:
                return Refusal(MISSION_INVALID_PARAM1, f"item {i}: vertex count {item.param1!r} "
                               "is not a number")
            if count < 3:
                return Refusal(MISSION_ERROR, f"item {i}: a polygon needs at least 3 vertices "
                                  f"(vertex count {item.param1!r})")
            polygon = (i, item.command, count, group)
    if complete and polygon is not None:
        first, _, n, _ = polygon
        return Refusal(MISSION_INVALID_PARAM1, f"the polygon of item {first} has {n} vertices, "
                          f"only {len(items) - first} given")
    return None


def fence_areas(items: Sequence[MissionItem], origin: tuple[float, float, float]) -> tuple[Area, ...]:
    """The areas of a valid fence list (:func:`fence_error` None), with coordinates in
    local north/east metres from ``origin`` (lat, lon deg, alt m AMSL)."""
    def ne(item: MissionItem) -> Point:
        north, east, _ = geodetic_to_ned(item.x * 1e-7, item.y * 1e-7, origin[2], origin)
        return north, east

    areas, i = [], 0
    while i < len(items):
        item = items[i]
        if item.command in POLYGONS:
            n = _vertex_count(item)
            areas.append(Area(item.command, i, _group(item),
                              vertices_ne_m=tuple(ne(v) for v in items[i:i + n])))
            i += n
            continue
        if item.command in CIRCLES:
            areas.append(Area(item.command, i, _group(item), center_ne_m=ne(item),
                              radius_m=float(item.param1)))
        i += 1
    return tuple(areas)


def outside_reason(areas: Sequence[Area], point: Point) -> str | None:
    """Why ``point`` is not allowed by the areas, or None if it is.

    Allowed: outside every exclusion area and, if there are inclusion areas, inside all the
    inclusion areas of at least one inclusion group (MAVLink's inclusion groups). With one
    group, which is what MAVSDK and QGroundControl upload (param2 = 0), that is inside every
    inclusion area: PX4's rule, which ignores the group.
    """
    for area in areas:
        if not area.inclusion and area.contains(point):
            return f"inside the {area.describe()}"
    groups: dict[int, list[Area]] = {}
    for area in areas:
        if area.inclusion:
            groups.setdefault(area.group, []).append(area)
    if not groups:
        return None
    outside = [next((a for a in group if not a.contains(point)), None) for group in groups.values()]
    if any(a is None for a in outside):
        return None
    if len(outside) == 1:
        return f"outside the {outside[0].describe()}"
    return f"outside every inclusion group ({len(outside)} groups)"
