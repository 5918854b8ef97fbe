"""Plans: the task lists that hold, take off, land, return and reposition.

A plan is a list of :mod:`tasks <autopilot.navigator.tasks>` flown in order;
the navigator builds one when a mode starts (and the mission runner one per
mission item) from the vehicle state at that moment. Heights are above home,
downs are NED.
"""

from __future__ import annotations

import math

import numpy as np

from ..core import VehicleState
from .config import NavigatorConfig
from .home import Home
from .tasks import LAND_PUSH_M, Climb, GoTo, HoldAt, Land, Ramp, landing_speed


class Planner:
    """Builds plans with the config's speeds and radii; heights are above ``home``."""

    def __init__(self, config: NavigatorConfig, home: Home):
        self.config = config
        self.home = home

    def down_at_height(self, height_m: float) -> float:
        """The down of a height above home."""
        return self.home.down_at_height(height_m)

    def hold(self, state: VehicleState, on_ground: bool, duration_s: float = math.inf) -> list:
        """Stay here: in the air at the current position, on the ground pressed onto it."""
        target = np.array(state.zeta_ned_m, dtype=float)
        if on_ground:
            target[2] = self.config.ground_down_m + LAND_PUSH_M
        return [HoldAt(target, duration_s)]

    def climb(self, state: VehicleState, end_down_m: float) -> list:
        """Vertical climb at the takeoff speed (MPC_TKO_SPEED, at most MPC_Z_VEL_MAX_UP) from
        here to ``end_down_m`` (none if higher)."""
        zeta = state.zeta_ned_m
        start = min(float(zeta[2]), self.config.ground_down_m)
        if end_down_m >= float(zeta[2]):
            return []
        return [Climb(float(zeta[0]), float(zeta[1]), start, end_down_m,
                      min(self.config.takeoff_speed_m_s, self.config.z_vel_max_up_m_s),
                      self.config.alt_acceptance_radius_m)]

    def goto(self, target_ned_m, radius_m: float | None = None, yaw_rad: float | None = None) -> GoTo:
        usable = radius_m is not None and math.isfinite(radius_m) and radius_m > 0.0
        radius = radius_m if usable else self.config.acceptance_radius_m    # PX4: 0 or NaN -> NAV_ACC_RAD
        return GoTo(target_ned_m, radius, self.config.alt_acceptance_radius_m, yaw_rad)

    def land(self, state: VehicleState, north_m: float | None = None, east_m: float | None = None) -> list:
        """Land here, or fly to (north, east) at the current altitude first and land there."""
        zeta = state.zeta_ned_m
        down = float(zeta[2])
        n = float(zeta[0]) if north_m is None or math.isnan(north_m) else north_m
        e = float(zeta[1]) if east_m is None or math.isnan(east_m) else east_m
        tasks = []
        if math.hypot(n - float(zeta[0]), e - float(zeta[1])) > self.config.acceptance_radius_m:
            tasks.append(self.goto((n, e, down)))
        return tasks + [Land(n, e, down, self.config.ground_down_m, self._landing_speed)]

    def return_to(self, state: VehicleState, route) -> list:
        """RETURN along ``route`` (an :class:`~.rtl.Return`), as PX4's RtlDirect flies it:
        climb in place to RTL_RETURN_ALT above the destination if lower, fly there at that
        altitude, descend (at MPC_Z_VEL_MAX_DN) to RTL_DESCEND_ALT above the destination if
        higher, hover
        RTL_LAND_DELAY (negative: stay there), land. A mission landing lands at once (as its
        NAV_LAND). A route along the mission (RTL_TYPE 2, 4) flies through its points, each
        at its own altitude, and on to the destination at the last one's, without the climb."""
        c = self.config
        dest = np.array(route.destination_ned_m, dtype=float)
        n, e = float(dest[0]), float(dest[1])
        tasks = [self.goto(p) for p in route.via_ned_m]
        if route.via_ned_m:
            cruise_down = float(route.via_ned_m[-1][2])
        else:
            zeta = state.zeta_ned_m
            cruise_down = min(float(zeta[2]), float(dest[2]) - c.rtl_return_alt_m)
            if float(zeta[2]) - cruise_down > c.alt_acceptance_radius_m:
                tasks.append(self.goto((zeta[0], zeta[1], cruise_down)))
        tasks.append(self.goto((n, e, cruise_down)))
        land_from = cruise_down
        if not route.lands_directly:
            land_from = max(cruise_down, float(dest[2]) - c.rtl_descend_alt_m)
            if land_from - cruise_down > c.alt_acceptance_radius_m:
                tasks.append(Ramp(n, e, cruise_down, land_from, c.descent_speed_m_s,
                                  c.alt_acceptance_radius_m))
            if c.rtl_land_delay_s != 0.0:
                tasks.append(HoldAt((n, e, land_from),
                                    math.inf if c.rtl_land_delay_s < 0.0 else c.rtl_land_delay_s))
        tasks.append(Land(n, e, land_from, c.ground_down_m, self._landing_speed))
        return tasks

    def reposition(self, state: VehicleState, on_ground: bool, target_ned_m,
                   yaw_rad: float | None) -> list:
        """Go to the target and hold there; from the ground, climb vertically to its altitude first."""
        climb = self.climb(state, float(target_ned_m[2])) if on_ground else []
        return climb + [HoldAt(target_ned_m, yaw_rad=yaw_rad)]

    def _landing_speed(self, height_m: float) -> float:
        c = self.config
        return landing_speed(height_m, min(c.land_speed_m_s, c.descent_speed_m_s), c.descent_speed_m_s,
                             c.land_alt1_m, c.land_alt2_m)
