"""The building blocks of every mode: hold a point, go to one, climb, land.

Each task turns the vehicle state into the *raw* position setpoint zeta_s of
one control step and says when it is complete. The controller conditions
every setpoint (rate limiter at v_max, then the critically damped filter), so
a task hands a step target and lets the conditioning shape the flight, with
two exceptions where PX4 prescribes a vertical speed: the takeoff climb, RETURN's
descent and the landing descent move their target as a ramp at that speed.

A task's ``yaw_rad`` (None: keep the current one) is adopted by the navigator
when the task starts.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

from ..core import VehicleState

LAND_PUSH_M = 0.5
"""How far below the ground a landing's target ends, so the vehicle settles firmly."""


def _horizontal_distance_m(a: np.ndarray, b: np.ndarray) -> float:
    return math.hypot(float(a[0] - b[0]), float(a[1] - b[1]))


class HoldAt:
    """Hold ``target_ned_m``; complete after ``duration_s`` (never, by default)."""

    def __init__(self, target_ned_m, duration_s: float = math.inf, yaw_rad: float | None = None):
        self.target_ned_m = np.array(target_ned_m, dtype=float)
        self.duration_s = duration_s
        self.yaw_rad = yaw_rad
        self._start_s: float | None = None

    def step(self, t_s: float, state: VehicleState, on_ground: bool) -> tuple[np.ndarray, bool]:
        if self._start_s is None:
            self._start_s = t_s
        return self.target_ned_m, t_s - self._start_s >= self.duration_s


class GoTo:
    """Fly to ``target_ned_m``; complete inside the horizontal and vertical acceptance radii."""

    def __init__(self, target_ned_m, radius_m: float, alt_radius_m: float,
                 yaw_rad: float | None = None):
        self.target_ned_m = np.array(target_ned_m, dtype=float)
        self.radius_m, self.alt_radius_m = radius_m, alt_radius_m
        self.yaw_rad = yaw_rad

    def step(self, t_s: float, state: VehicleState, on_ground: bool) -> tuple[np.ndarray, bool]:
        zeta = state.zeta_ned_m
        reached = (_horizontal_distance_m(zeta, self.target_ned_m) <= self.radius_m
                   and abs(float(zeta[2]) - self.target_ned_m[2]) <= self.alt_radius_m)
        return self.target_ned_m, reached


class Ramp:
    """Move the target vertically from ``start_down_m`` to ``end_down_m`` at ``speed_m_s``
    above (north, east); complete once the ramp has ended and the vehicle is within
    ``alt_radius_m`` of its end. (RETURN's descent to RTL_DESCEND_ALT.)"""

    yaw_rad = None

    def __init__(self, north_m: float, east_m: float, start_down_m: float, end_down_m: float,
                 speed_m_s: float, alt_radius_m: float):
        self.north_m, self.east_m = north_m, east_m
        self.start_down_m, self.end_down_m = start_down_m, end_down_m
        self.speed_m_s, self.alt_radius_m = speed_m_s, alt_radius_m
        self._start_s: float | None = None

    @property
    def target_ned_m(self) -> np.ndarray:
        return np.array([self.north_m, self.east_m, self.end_down_m])

    def step(self, t_s: float, state: VehicleState, on_ground: bool) -> tuple[np.ndarray, bool]:
        if self._start_s is None:
            self._start_s = t_s
        travel = self.speed_m_s * (t_s - self._start_s)
        span = self.end_down_m - self.start_down_m
        down = self.end_down_m if travel >= abs(span) else self.start_down_m + math.copysign(travel, span)
        done = down == self.end_down_m and abs(float(state.zeta_ned_m[2]) - down) <= self.alt_radius_m
        return np.array([self.north_m, self.east_m, down]), done


class Climb(Ramp):
    """The takeoff climb: a :class:`Ramp` up at MPC_TKO_SPEED (landed state TAKEOFF)."""


class Land:
    """Descend above (north, east) at ``speed_at(height_m)`` until the land detector says
    on the ground; the target ends ``LAND_PUSH_M`` below the ground and stays there."""

    yaw_rad = None

    def __init__(self, north_m: float, east_m: float, start_down_m: float, ground_down_m: float,
                 speed_at: Callable[[float], float]):
        self.north_m, self.east_m = north_m, east_m
        self.down_m = start_down_m
        self.ground_down_m = ground_down_m
        self.speed_at = speed_at
        self._last_s: float | None = None

    def step(self, t_s: float, state: VehicleState, on_ground: bool) -> tuple[np.ndarray, bool]:
        dt = 0.0 if self._last_s is None else t_s - self._last_s
        self._last_s = t_s
        speed = self.speed_at(self.ground_down_m - self.down_m)
        self.down_m = min(self.down_m + speed * dt, self.ground_down_m + LAND_PUSH_M)
        return np.array([self.north_m, self.east_m, self.down_m]), on_ground


def landing_speed(height_m: float, land_speed_m_s: float, descent_speed_m_s: float,
                  alt1_m: float, alt2_m: float) -> float:
    """PX4's landing profile: ``descent_speed`` above alt1, ``land_speed`` below alt2,
    linear in between (MPC_LAND_ALT1, MPC_LAND_ALT2)."""
    if height_m >= alt1_m:
        return descent_speed_m_s
    if height_m <= alt2_m or alt1_m <= alt2_m:
        return land_speed_m_s
    f = (height_m - alt2_m) / (alt1_m - alt2_m)
    return land_speed_m_s + f * (descent_speed_m_s - land_speed_m_s)


class Descend:
    """PX4's Descend (FlightTaskDescend): land without a horizontal position. Level (the
    velocity demand's horizontal part is the velocity flown, so the velocity loop asks for
    no horizontal force), keep the heading, and go down at MPC_LAND_SPEED; without a valid
    vertical velocity, with PX4's constant 0.3 m/s² instead (a crash landing). The velocity
    loop turns a velocity error e into an acceleration e / ``velocity_tau_s`` (m / k_vI)."""

    yaw_rad = None
    CRASH_ACCEL_M_S2 = 0.3

    def __init__(self, land_speed_m_s: float, velocity_tau_s: float):
        self.land_speed_m_s, self.velocity_tau_s = land_speed_m_s, velocity_tau_s

    def velocity(self, state: VehicleState, vertical_valid: bool) -> tuple[float, float, float]:
        vn, ve, vd = (float(v) for v in state.v_I_ned_m_s)
        down = self.land_speed_m_s if vertical_valid else vd + self.CRASH_ACCEL_M_S2 * self.velocity_tau_s
        return vn, ve, down
