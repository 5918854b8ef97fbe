"""The navigator flying the real controller against the real simulator, in one process.

Coupled as `verification/run.py` couples them, but from the ground: the
simulator starts landed at the origin with the rotors stopped, arming resets
the controller there with zero rotor thrust, and an auto-disarm request stops
the rotors, as the vehicle does.
"""

from __future__ import annotations

import numpy as np

from airframes import load_airframe
from autopilot.core import FlightController, PositionSetpoint, VehicleState
from autopilot.navigator import NavigatorConfig, Navigator
from autopilot.navigator.speed import navigator_speed_m_s
from autopilot.params import ParamStore
from sim import Simulator


def measured_state(m) -> VehicleState:
    return VehicleState(zeta_ned_m=np.asarray(m.position_ned_m, dtype=float),
                        v_I_ned_m_s=np.asarray(m.velocity_ned_m_s, dtype=float),
                        eta_rad=np.asarray(m.euler_rad, dtype=float),
                        w_frd_rad_s=np.asarray(m.body_rate_frd_rad_s, dtype=float))


class SimFlight:
    """Navigator -> FlightController -> Simulator, one control period per step."""

    def __init__(self, airframe: str = "starmac", config: NavigatorConfig = NavigatorConfig()):
        af = load_airframe(airframe)
        self.base_config = ParamStore(af).controller_config()
        self.Ts_s = self.base_config.Ts_s
        self.sim = Simulator(af, start_hovering=False)
        self.fc = FlightController(self.base_config)
        self.nav = Navigator(config)
        self.armed = False
        self.events: list = []
        self.disarmed_at_s: float | None = None
        self.max_height_m = 0.0

    @property
    def t_s(self) -> float:
        return self.sim.time_s

    def state(self) -> VehicleState:
        return measured_state(self.sim.measure())

    @property
    def position(self) -> np.ndarray:
        return self.state().zeta_ned_m

    def arm(self) -> None:
        self.fc.reset(self.state(), rotor_thrust_N=0.0)
        self.armed = True

    def run(self, seconds: float, until=None) -> bool:
        """Fly ``seconds`` of simulation time, or until ``until(self)`` is true (returns True then)."""
        for _ in range(int(round(seconds / self.Ts_s))):
            self.step()
            if until is not None and until(self):
                return True
        return False

    def step(self) -> None:
        state = self.state()
        out = self.nav.step(self.t_s, state, self.armed)
        self.events += out.events
        thrust = np.zeros(4)
        if self.armed:
            thrust = self.fc.step(state, out.setpoint, self._speed_limit(out)).thrust_cmd_N
        if out.disarm and self.armed:
            self.armed, self.disarmed_at_s, thrust = False, self.t_s, np.zeros(4)
        self.max_height_m = max(self.max_height_m, -float(state.zeta_ned_m[2]))
        self.sim.advance(thrust, self.Ts_s)

    def _speed_limit(self, out) -> float | None:
        """As the vehicle: the navigator's speeds drive the rate limiter (None: SP_V_MAX)."""
        if not isinstance(out.setpoint, PositionSetpoint):
            return None
        delta = np.subtract(out.setpoint.zeta_s_ned_m, self.fc.conditioner.rate_limiter.value)
        return navigator_speed_m_s(self.nav.config, out.speed_limit_m_s, delta)

    def of_type(self, cls) -> list:
        return [e for e in self.events if isinstance(e, cls)]
