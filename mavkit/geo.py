"""Flat-earth conversion between the local NED frame and geodetic coordinates.

The local NED origin is the home position; north is an arc of meridian and east
an arc of the home's parallel on a sphere of the WGS-84 equatorial radius
(equirectangular), so a round trip is exact, and a distance of a kilometre
differs from the great circle on that sphere by at most a few centimetres. The
simulator (GPS, HIL_STATE_QUATERNION) and the autopilot (HOME_POSITION,
GLOBAL_POSITION_INT, DO_REPOSITION, missions) use this one conversion.
"""

from __future__ import annotations

import math

__all__ = ["EARTH_RADIUS_M", "PX4_SITL_HOME", "ned_to_geodetic", "geodetic_to_ned"]

EARTH_RADIUS_M = 6_378_137.0
"""Sphere radius of the flat-earth conversion: the WGS-84 semi-major axis."""

PX4_SITL_HOME = (47.397742, 8.545594, 488.0)
"""PX4 SITL's default home (lat deg, lon deg, alt m AMSL), the default local NED origin of
both processes; the MAVSDK examples fly around it."""


def ned_to_geodetic(north_m: float, east_m: float, down_m: float,
                    home: tuple[float, float, float]) -> tuple[float, float, float]:
    """``(lat_deg, lon_deg, alt_m AMSL)`` of an NED position relative to ``home``
    ``(lat_deg, lon_deg, alt_m AMSL)``."""
    lat0, lon0, alt0 = home
    lat = lat0 + math.degrees(north_m / EARTH_RADIUS_M)
    lon = lon0 + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))
    return lat, lon, alt0 - down_m


def geodetic_to_ned(lat_deg: float, lon_deg: float, alt_m: float,
                    home: tuple[float, float, float]) -> tuple[float, float, float]:
    """``(north_m, east_m, down_m)`` relative to ``home`` of a geodetic position
    (the inverse of :func:`ned_to_geodetic`)."""
    lat0, lon0, alt0 = home
    north = math.radians(lat_deg - lat0) * EARTH_RADIUS_M
    east = math.radians(lon_deg - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    return north, east, alt0 - alt_m
