"""The navigator flying the real controller against the real simulator, in one process.

Coupled as `verification/run.py` couples them, but from the ground: the
simulator starts landed at the origin with the rotors stopped, arming resets
the controller there with zero rotor thrust, and an auto-disarm request stops
the rotors, as the vehicle does.
"""

from __future__ import annotations

import numpy as np

from airframes import load_airframe
from autopilot.core import FlightController, VehicleState
from autopilot.navigator import NavigatorConfig, Navigator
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
        self._v_max = self.base_config.v_max_m_s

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
            self._apply_speed_limit(out.speed_limit_m_s)
            thrust = self.fc.step(state, out.setpoint).thrust_cmd_N
        if out.disarm and self.armed:
            self.armed, self.disarmed_at_s, thrust = False, self.t_s, np.zeros(4)
        self.max_height_m = max(self.max_height_m, -float(state.zeta_ned_m[2]))
        self.sim.advance(thrust, self.Ts_s)

    def _apply_speed_limit(self, limit: float | None) -> None:
        v_max = self.base_config.v_max_m_s if limit is None else min(limit, self.base_config.v_max_m_s)
        if v_max != self._v_max:
            self._v_max = v_max
            self.fc.configure(self.base_config.with_values(v_max_m_s=v_max))

    def of_type(self, cls) -> list:
        return [e for e in self.events if isinstance(e, cls)]
