"""Home: the return point, and the local NED origin every position is measured from.

The origin (lat, lon, alt AMSL of NED (0, 0, 0)) is fixed for a flight: positions,
geofences and mission items are converted with it. Home starts on the ground under the
origin and moves with DO_SET_HOME; RETURN flies to it and relative altitudes are
measured from it, as in PX4.
"""

from __future__ import annotations

import numpy as np

from mavkit.geo import geodetic_to_ned, ned_to_geodetic


class Home:
    def __init__(self, origin: tuple[float, float, float], ground_down_m: float = 0.0):
        self.origin = tuple(float(v) for v in origin)
        self.ned_m = np.array([0.0, 0.0, ground_down_m])

    @property
    def geodetic(self) -> tuple[float, float, float]:
        """(lat deg, lon deg, alt m AMSL) of home."""
        return ned_to_geodetic(*self.ned_m.tolist(), self.origin)

    @property
    def down_m(self) -> float:
        return float(self.ned_m[2])

    def down_at_height(self, height_m: float) -> float:
        """The down of a height above home."""
        return self.down_m - height_m

    def set_ned(self, ned_m) -> None:
        self.ned_m = np.array(ned_m, dtype=float)

    def set_geodetic(self, lat_deg: float, lon_deg: float, alt_amsl_m: float) -> None:
        self.ned_m = np.array(geodetic_to_ned(lat_deg, lon_deg, alt_amsl_m, self.origin))
