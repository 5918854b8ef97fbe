"""A kinematic vehicle for the navigator's unit tests, and a loop that flies it.

The position follows a position setpoint with first-order dynamics (time
constant ``tau_s``, speed capped at ``v_max``), or integrates a velocity
setpoint; the ground (down = 0) stops it; yaw follows its setpoint the same way.
"""

from __future__ import annotations

import math

import numpy as np

from autopilot.core import PositionSetpoint, VehicleState
from autopilot.navigator import Navigator, NavigatorConfig


class KinematicVehicle:
    def __init__(self, position=(0.0, 0.0, 0.0), yaw_rad: float = 0.0, tau_s: float = 0.3,
                 v_max_m_s: float = 3.0):
        self.zeta = np.array(position, dtype=float)
        self.v = np.zeros(3)
        self.psi = yaw_rad
        self.tau_s, self.v_max_m_s = tau_s, v_max_m_s

    def state(self) -> VehicleState:
        return VehicleState(self.zeta.copy(), self.v.copy(), np.array([0.0, 0.0, self.psi]), np.zeros(3))

    def advance(self, setpoint, dt_s: float) -> None:
        if isinstance(setpoint, PositionSetpoint):
            v = (np.asarray(setpoint.zeta_s_ned_m) - self.zeta) / self.tau_s
        else:
            v = np.array(setpoint.v_d_ned_m_s, dtype=float)
        speed = float(np.linalg.norm(v))
        self.v = v if speed <= self.v_max_m_s else v * (self.v_max_m_s / speed)
        self.zeta = self.zeta + self.v * dt_s
        if self.zeta[2] > 0.0:                      # the ground
            self.zeta[2], self.v[2] = 0.0, 0.0
        self.psi += math.remainder(setpoint.psi_s_rad - self.psi, math.tau) * dt_s / self.tau_s


class KinematicFlight:
    """Navigator + kinematic vehicle at ``dt_s``; keeps every event and the last output."""

    def __init__(self, config: NavigatorConfig = NavigatorConfig(), dt_s: float = 0.02, **vehicle):
        self.nav = Navigator(config)
        self.vehicle = KinematicVehicle(**vehicle)
        self.dt_s = dt_s
        self.t_s = 0.0
        self.armed = False
        self.events: list = []
        self.out = None
        self.disarmed_at_s: float | None = None

    @property
    def position(self) -> np.ndarray:
        return self.vehicle.zeta

    def run(self, seconds: float, until=None) -> bool:
        for _ in range(int(round(seconds / self.dt_s))):
            self.step()
            if until is not None and until(self):
                return True
        return False

    def step(self) -> None:
        self.out = self.nav.step(self.t_s, self.vehicle.state(), self.armed)
        self.events += self.out.events
        if self.out.disarm and self.armed:
            self.armed, self.disarmed_at_s = False, self.t_s
        if self.armed:
            self.vehicle.advance(self.out.setpoint, self.dt_s)
        self.t_s += self.dt_s

    def arm(self) -> None:
        """Arm, and step once so that the navigator has seen it."""
        if self.out is None:
            self.step()             # the navigator has seen the vehicle disarmed
        self.armed = True
        self.step()

    def of_type(self, cls) -> list:
        return [e for e in self.events if isinstance(e, cls)]

    def take_events(self) -> list:
        events, self.events = self.events, []
        return events
