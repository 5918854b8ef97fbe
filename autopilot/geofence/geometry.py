"""Plane geometry of fence areas, in local north/east metres (the vehicle's flat earth)."""

from __future__ import annotations

import math
from typing import Sequence

Point = tuple[float, float]
"""(north m, east m)."""


def inside_polygon(point: Point, vertices: Sequence[Point]) -> bool:
    """Whether ``point`` is inside the simple polygon ``vertices`` (in order, either sense,
    not closed), by the even-odd crossing rule (W. R. Franklin's PNPOLY, as PX4's
    ``Geofence::insidePolygon``). Points exactly on an edge may go either way."""
    n, e = point
    inside = False
    j = len(vertices) - 1
    for i in range(len(vertices)):
        (ni, ei), (nj, ej) = vertices[i], vertices[j]
        if (ei > e) != (ej > e) and n < (nj - ni) * (e - ei) / (ej - ei) + ni:
            inside = not inside
        j = i
    return inside


def inside_circle(point: Point, center: Point, radius_m: float) -> bool:
    """Strictly closer than ``radius_m`` to ``center`` (PX4's ``insideCircle``)."""
    return math.hypot(point[0] - center[0], point[1] - center[1]) < radius_m
