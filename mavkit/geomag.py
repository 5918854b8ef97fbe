"""The World Magnetic Model at a place, for both processes: the simulator's magnetometer
field (``sim.sensors``) and the autopilot's EKF2_MAG_DECL (PX4's EKF2_DECL_TYPE geo lookup)."""

from __future__ import annotations

import math

WMM_DECIMAL_YEAR = 2025.0
"""The date of the field: fixed, so that runs do not depend on the clock."""


def earth_field_ned_gauss(lat_deg: float, lon_deg: float, alt_m: float,
                          decimal_year: float = WMM_DECIMAL_YEAR) -> tuple[float, float, float]:
    """The main field (north, east, down) in gauss from the World Magnetic Model 2025."""
    from pygeomag import GeoMag      # parses its coefficient file; only needed at start

    result = GeoMag(coefficients_file="wmm/WMM_2025.COF").calculate(
        glat=lat_deg, glon=lon_deg, alt=alt_m / 1000.0, time=decimal_year,
        allow_date_outside_lifespan=True)
    return result.x * 1e-5, result.y * 1e-5, result.z * 1e-5      # nT -> gauss


def declination_deg(lat_deg: float, lon_deg: float, alt_m: float,
                    decimal_year: float = WMM_DECIMAL_YEAR) -> float:
    """Magnetic declination (east positive) at a place, degrees."""
    north, east, _ = earth_field_ned_gauss(lat_deg, lon_deg, alt_m, decimal_year)
    return math.degrees(math.atan2(east, north))
