"""A commander driven by a clock stepped by hand (deterministic: no sockets, no wall clock)."""

from __future__ import annotations

from dataclasses import replace

from autopilot.commander import BatteryReading, Commander, CommanderConfig
from autopilot.navigator.modes import FlightMode
from autopilot.state_source import ALL_VALID

DT_S = 0.02


class Stepper:
    """Commander + the inputs a vehicle gives it; :meth:`run` advances simulation time."""

    def __init__(self, **config):
        self.c = Commander(replace(CommanderConfig(), **config))
        self.t_s = 0.0
        self.armed = False
        self.user_mode = FlightMode.HOLD
        self.updated = False
        self.valid = ALL_VALID
        self.offboard_fresh = False
        self.manual_control_s: float | None = None
        self.geofence: str | None = None
        self.mission = False
        self.gcs_every_s: float | None = None       # send GCS heartbeats at this period
        self.sticks = False                         # manual-control input every step
        self.battery: BatteryReading | None = None  # reported at 10 Hz when set
        self.modes: list[tuple[float, FlightMode]] = []
        self.notices: list[tuple[int, str]] = []
        self._next_heartbeat_s = 0.0
        self._next_battery_s = 0.0

    def set_mode(self, mode: FlightMode) -> None:
        self.user_mode, self.updated = mode, True

    def arm(self) -> None:
        self.armed = True

    def step(self) -> FlightMode:
        t = self.t_s
        if self.gcs_every_s is not None and t >= self._next_heartbeat_s:
            self.c.gcs_heartbeat(t)
            self._next_heartbeat_s = t + self.gcs_every_s
        if self.battery is not None and t >= self._next_battery_s:
            self.c.battery_status(t, self.battery)
            self._next_battery_s = t + 0.1
        if self.sticks:
            self.manual_control_s = t
        mc = self.manual_control_s
        mode = self.c.update(t, self.armed, self.user_mode, self.updated, self.valid, self.offboard_fresh,
                             None if mc is None else t - mc, self.geofence, self.mission)
        self.updated = False
        self.user_mode = self.c.user_mode
        if not self.modes or self.modes[-1][1] is not mode:
            self.modes.append((round(t, 6), mode))
        self.notices += self.c.take_notices()
        self.t_s = round(t + DT_S, 9)
        return mode

    def run(self, seconds: float, until=None) -> bool:
        for _ in range(int(round(seconds / DT_S))):
            self.step()
            if until is not None and until(self):
                return True
        return False

    @property
    def mode(self) -> FlightMode:
        return self.c.nav_mode

    def texts(self) -> list[str]:
        return [text for _, text in self.notices]

    def first_time(self, mode: FlightMode) -> float | None:
        return next((t for t, m in self.modes if m is mode), None)


def battery(remaining: float) -> BatteryReading:
    return BatteryReading(voltage_V=15.0, current_A=10.0, consumed_mAh=100.0, remaining=remaining)
