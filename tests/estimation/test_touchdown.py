"""The Hummingbird flying its estimate lands: the whole Vehicle (commander, navigator, land
detector, controller) on ``autopilot.estimation`` fed by ``sim.sensors`` from the real
simulator, in one process and on simulation time only (seed 0, as the SITL fixtures).

The estwire bug: at touchdown the simulator stopped the vehicle without the accelerometer
feeling it, so the estimate kept descending (0.7 m/s) into the ground for seconds and its
vertical velocity and accelerometer bias were wrong after every landing."""

from __future__ import annotations

import numpy as np

from airframes import load_airframe
from autopilot.navigator.events import LandedState
from autopilot.navigator.modes import FlightMode
from autopilot.params import ParamStore
from autopilot.params.definitions import STATE_SOURCE_ESTIMATOR
from autopilot.vehicle import Vehicle
from mavkit.geo import PX4_SITL_HOME
from mavkit.geomag import declination_deg
from sim import Simulator
from sim.sensors import Sensors


class EstimatedVehicle:
    """A Vehicle flying its estimate of the simulator, from the ground."""

    def __init__(self, airframe: str = "hummingbird", seed: int = 0):
        af = load_airframe(airframe)
        store = ParamStore(af)
        store.set("EKF2_MAG_DECL", round(declination_deg(*PX4_SITL_HOME), 3))
        store.set("EST_SOURCE", STATE_SOURCE_ESTIMATOR)
        self.vehicle = Vehicle(store)
        self.sim = Simulator(af, seed=seed, start_hovering=False)
        self.Ts_s = af.control.Ts_s
        self.sensors = Sensors(seed=seed, imu_period_s=self.Ts_s)
        self.t_us = 0
        self.rows = []          # (t_s, true down, estimated down, estimated v down, landed, armed, landed state)
        self.texts: list[str] = []

    def step(self) -> None:
        v, est, t = self.vehicle, self.vehicle.estimator, self.t_us * 1e-6
        y = self.sim.true_signals()[0]
        r = self.sensors.sample(t, y)
        state = est.step(t, r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss,
                         None if r.baro is None else r.baro.pressure_alt_m, r.gps)
        thrust = v.on_sensors(self.t_us, state, est.validity())
        self.texts += [e.text for e in v.take_events()]
        v.take_nav_events()
        self.sim.advance([0.0] * 4 if thrust is None else thrust, self.Ts_s)
        self.rows.append((t, y[2], float(state.zeta_ned_m[2]), float(state.v_I_ned_m_s[2]),
                          self.sim.landed, v.armed, v.navigator.landed_state))
        self.t_us += round(self.Ts_s * 1e6)

    def run(self, seconds: float, until=None) -> bool:
        for _ in range(round(seconds / self.Ts_s)):
            self.step()
            if until is not None and until(self):
                return True
        return False


def test_after_touchdown_the_estimate_stops_and_the_vehicle_lands_and_disarms():
    """GIVEN the Hummingbird on its estimate hovering 2.5 m up WHEN it lands THEN at touchdown
    the estimated vertical velocity drops to rest within 0.3 s and the estimate stays where it
    touched down (it sank 0.7 m below it before the fix); the land detector says on the ground
    once and for all (no LANDING again) and it disarms LNDMC_TRIG_TIME + COM_DISARM_LAND
    after touchdown."""
    s = EstimatedVehicle()
    v = s.vehicle
    assert s.run(30.0, until=lambda s: v.estimator.ready)
    assert v.takeoff(2.5) is None and v.arm() is None
    assert s.run(30.0, until=lambda s: v.mode is FlightMode.HOLD
                 and s.sim.truth().position_ned_m[2] < -1.0)
    s.run(3.0)
    assert v.land() is None
    assert s.run(60.0, until=lambda s: not v.armed)
    s.run(5.0)
    rows = np.array([(t, d, ed, evd, landed, armed) for t, d, ed, evd, landed, armed, _ in s.rows])
    states = [r[6] for r in s.rows]
    k = int(np.argmax((rows[:, 1] > -1e-3) & (rows[:, 0] > 15.0)))   # the touchdown (after takeoff)
    t0, down0 = rows[k, 0], rows[k, 2]
    after = rows[:, 0] >= t0 + 0.3
    assert rows[k - 1, 3] > 0.5                                 # landing at about 0.7 m/s
    assert np.all(np.abs(rows[after, 3]) < 0.15), np.abs(rows[after, 3]).max()
    assert np.all(np.abs(rows[rows[:, 0] >= t0, 2] - down0) < 0.3), np.abs(rows[rows[:, 0] >= t0, 2] - down0).max()
    on_ground = states.index(LandedState.ON_GROUND, k)
    assert LandedState.LANDING not in states[on_ground:]
    disarmed = int(np.argmax(rows[k:, 5] == 0)) + k
    assert rows[disarmed, 0] - t0 < 1.0 + 2.0 + 1.0, rows[disarmed, 0] - t0
    assert "Disarmed: landed" in s.texts
