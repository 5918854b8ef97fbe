"""The whole Vehicle (commander, navigator, controller) against the real simulator, in one
process and on simulation time only: the state goes through the ground-truth state source
as the node feeds it (an ODOMETRY message, NaN where a failed sensor can no longer see)."""

from __future__ import annotations

import math

import numpy as np

from airframes import load_airframe
from autopilot.commander import BatteryReading
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import euler_to_quaternion
from autopilot.navigator.modes import FlightMode
from autopilot.params import ParamStore
from autopilot.state_source import GroundTruthSource
from autopilot.vehicle import Vehicle
from sim import Simulator
from sim.measurement import Y_BODY_RATE, Y_EULER, Y_POSITION, Y_VELOCITY

NAN = math.nan
GPS_OFF = ("x", "y", "vx", "vy")
GPS_AND_BARO_OFF = GPS_OFF + ("z", "vz")


class SimVehicle:
    """A Vehicle flying the simulator from the ground; ``hidden`` ODOMETRY fields are NaN."""

    def __init__(self, airframe: str = "starmac", **params):
        af = load_airframe(airframe)
        store = ParamStore(af)
        for name, value in params.items():
            store.set(name, value)
        self.vehicle = Vehicle(store)
        self.sim = Simulator(af, start_hovering=False)
        self.source = GroundTruthSource()
        self.Ts_us = round(af.control.Ts_s * 1e6)
        self.t_us = 0
        self.hidden: tuple[str, ...] = ()
        self.gcs_every_s: float | None = None
        self.battery = None                 # callable t_s -> remaining (0..1), reported at 10 Hz
        self.modes: list[tuple[float, FlightMode]] = []
        self.texts: list[str] = []
        self.max_height_m = 0.0
        self._next_gcs_s = 0.0
        self._next_battery_s = 0.0

    @property
    def t_s(self) -> float:
        return self.t_us * 1e-6

    @property
    def position(self) -> np.ndarray:
        return np.array(self.sim.truth().position_ned_m)

    @property
    def landed(self) -> bool:
        return self.sim.true_signals()[1]

    def odometry(self):
        y = self.sim.measured_signals()[0]
        (x, yy, z), (vx, vy, vz) = y[Y_POSITION], y[Y_VELOCITY]
        fields = dict(x=x, y=yy, z=z, vx=vx, vy=vy, vz=vz)
        for name in self.hidden:
            fields[name] = NAN
        q = euler_to_quaternion(*y[Y_EULER])
        p, r, yr = y[Y_BODY_RATE]
        return mav.MAVLink_odometry_message(self.t_us, 1, 1, fields["x"], fields["y"], fields["z"], list(q),
                                            fields["vx"], fields["vy"], fields["vz"], p, r, yr,
                                            [NAN] * 21, [NAN] * 21)

    def step(self) -> None:
        v, t = self.vehicle, self.t_s
        if self.gcs_every_s is not None and t >= self._next_gcs_s:
            v.gcs_heartbeat()
            self._next_gcs_s = t + self.gcs_every_s
        if self.battery is not None and t >= self._next_battery_s:
            v.battery_status(self.t_us, BatteryReading(15.0, 8.0, 100.0, self.battery(t)))
            self._next_battery_s = t + 0.1
        estimate = self.source.from_odometry(self.odometry())
        thrust = v.on_sensors(self.t_us, estimate.state, estimate.valid)
        if not self.modes or self.modes[-1][1] is not v.mode:
            self.modes.append((round(t, 6), v.mode))
        self.texts += [e.text for e in v.take_events()]
        v.take_nav_events()
        self.sim.advance([0.0] * 4 if thrust is None else thrust, self.Ts_us * 1e-6)
        self.max_height_m = max(self.max_height_m, -float(self.position[2]))
        self.t_us += self.Ts_us

    def run(self, seconds: float, until=None) -> bool:
        for _ in range(int(round(seconds * 1e6 / self.Ts_us))):
            self.step()
            if until is not None and until(self):
                return True
        return False

    def take_off(self, alt_m: float = 2.5) -> None:
        self.step()
        assert self.vehicle.takeoff(alt_m) is None
        assert self.vehicle.arm() is None
        assert self.run(20.0, until=lambda s: s.vehicle.mode is FlightMode.HOLD and s.max_height_m > alt_m - 0.2)

    def first_time(self, mode: FlightMode) -> float | None:
        return next((t for t, m in self.modes if m is mode), None)
