"""Flat-earth conversion between the local NED frame and geodetic coordinates.

The local NED origin is the home position; north and east are arcs on a sphere
of the WGS-84 equatorial radius (the same conversion the simulator uses), so a
round trip is exact and distances are right to well below a millimetre over the
few kilometres a SITL flies.
"""

from __future__ import annotations

import math

EARTH_RADIUS_M = 6_378_137.0


def ned_to_geodetic(north_m: float, east_m: float, down_m: float,
                    home: tuple[float, float, float]) -> tuple[float, float, float]:
    """NED from home -> (lat deg, lon deg, alt m AMSL), flat earth."""
    lat0, lon0, alt0 = home
    lat = lat0 + math.degrees(north_m / EARTH_RADIUS_M)
    lon = lon0 + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(lat0))))
    return lat, lon, alt0 - down_m


def geodetic_to_ned(lat_deg: float, lon_deg: float, alt_m: float,
                    home: tuple[float, float, float]) -> tuple[float, float, float]:
    lat0, lon0, alt0 = home
    north = math.radians(lat_deg - lat0) * EARTH_RADIUS_M
    east = math.radians(lon_deg - lon0) * EARTH_RADIUS_M * math.cos(math.radians(lat0))
    return north, east, alt0 - alt_m
