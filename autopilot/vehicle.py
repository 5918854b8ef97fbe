"""The vehicle's own logic between the MAVLink adapter and the control law.

Arming, the current setpoint, a scripted flight, lockstep bookkeeping (a
duplicate sensor sample gets the cached answer, time going backwards means the
simulator restarted), sensor health and the sector monitor's status
transitions. No sockets and no clock: the adapter feeds sensor samples with
their simulation time and reads back rotor commands and events.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .core import (ControlOutput, FlightController, PositionSetpoint, SectorReport, Status,
                   VehicleState, VelocitySetpoint)
from .flights import Flight
from .params import ParamStore

SEVERITY_INFO = 6
SEVERITY_WARNING = 4
SEVERITY_CRITICAL = 2


@dataclass(frozen=True, slots=True)
class Event:
    """Something the ground station should be told (a STATUSTEXT)."""

    severity: int       # MAV_SEVERITY
    text: str


LOOP_NAMES = ("angular momentum (k_yw)", "attitude (k_eta)", "velocity (k_vI)", "position (k_zeta)")


class Vehicle:
    def __init__(self, params: ParamStore, flight: Flight | None = None):
        self.params = params
        self.config = params.controller_config()
        self.controller = FlightController(self.config)
        self.monitor = params.stability_monitor()
        self.flight = flight
        self.armed = False
        self.setpoint: PositionSetpoint | VelocitySetpoint | None = None
        self.time_us: int | None = None
        self.state: VehicleState | None = None
        self.output: ControlOutput | None = None
        self.sensors_healthy = False
        self.events: list[Event] = []
        self._thrust_cmd_N: np.ndarray | None = None
        self._statuses: tuple[Status, ...] | None = None

    # -- lockstep ---------------------------------------------------------------------------
    def on_sensors(self, time_us: int, state: VehicleState) -> np.ndarray | None:
        """One control step at simulation time ``time_us``; returns rotor thrust commands
        (None while disarmed). A repeated time gets the same answer without a new step."""
        if self.time_us is not None and time_us == self.time_us:
            return self._thrust_cmd_N
        if self.time_us is not None and time_us < self.time_us:
            self._simulator_restarted()
        first = self.time_us is None
        self.time_us, self.state = time_us, state
        self.sensors_healthy = True
        if first and self.flight is not None:
            self._start_flight(state)
        self._thrust_cmd_N = self._control(state) if self.armed else None
        return self._thrust_cmd_N

    def _control(self, state: VehicleState) -> np.ndarray:
        if self.flight is not None:
            zeta_s, psi_s = self.flight.setpoint(self.time_us * 1e-6)
            setpoint = PositionSetpoint(zeta_s, psi_s)
        else:
            setpoint = self.setpoint or PositionSetpoint(np.array(state.zeta_ned_m, dtype=float),
                                                         float(state.eta_rad[2]))
        self.output = self.controller.step(state, setpoint)
        self.monitor.update(self.output.signals)
        return self.output.thrust_cmd_N

    def _start_flight(self, state: VehicleState) -> None:
        """A scripted flight starts airborne and armed, exactly as `sectorpilot verify` does."""
        self.controller.reset(state, rotor_thrust_N=self.config.hover_thrust_N / 4)
        self.monitor.reset()
        self.armed = True
        self.events.append(Event(SEVERITY_INFO, f"Flying scripted flight '{self.flight.name}'"))

    def _simulator_restarted(self) -> None:
        self.armed = False
        self.setpoint = None
        self.output = None
        self.time_us = None
        self.events.append(Event(SEVERITY_WARNING, "Simulator restarted (time went backwards): disarmed"))

    def sensors_lost(self) -> None:
        """The adapter saw no sensor sample for too long (by its wall clock)."""
        if self.sensors_healthy:
            self.sensors_healthy = False
            self.events.append(Event(SEVERITY_CRITICAL, "Simulator link lost: sensors unhealthy"))

    # -- commands ---------------------------------------------------------------------------
    def arm(self, force: bool = False) -> str | None:
        """Arm; returns None when armed, else the reason it was refused."""
        if self.armed:
            return None
        if not force:
            if not self.sensors_healthy or self.state is None:
                return "Arming denied: sensors unhealthy (no simulator data)"
        if self.state is not None:
            self.controller.reset(self.state, rotor_thrust_N=0.0)
            self.setpoint = PositionSetpoint(np.array(self.state.zeta_ned_m, dtype=float),
                                             float(self.state.eta_rad[2]))
        self.monitor.reset()
        self._statuses = None
        self.armed = True
        self.events.append(Event(SEVERITY_INFO, "Armed"))
        return None

    def disarm(self) -> None:
        if self.armed:
            self.armed = False
            self._thrust_cmd_N = None
            self.events.append(Event(SEVERITY_INFO, "Disarmed"))

    def set_setpoint(self, setpoint: PositionSetpoint | VelocitySetpoint) -> None:
        self.setpoint = setpoint

    # -- monitor ----------------------------------------------------------------------------
    def sector_reports(self) -> tuple[SectorReport, ...]:
        """The four loops' reports; queues a STATUSTEXT when a loop turns violated or recovers."""
        reports = self.monitor.reports(self.controller.gains)
        statuses = tuple(r.status for r in reports)
        previous = self._statuses
        self._statuses = statuses
        if previous is not None:
            for r, before in zip(reports, previous):
                if r.status is Status.VIOLATED and before is not Status.VIOLATED:
                    self.events.append(Event(SEVERITY_WARNING, f"Sector: {LOOP_NAMES[r.loop]} violated "
                                             f"Corollary 1 (margin {r.margin:.2f})"))
                elif before is Status.VIOLATED and r.status is not Status.VIOLATED:
                    self.events.append(Event(SEVERITY_INFO, f"Sector: {LOOP_NAMES[r.loop]} recovered"))
        return reports

    def take_events(self) -> list[Event]:
        events, self.events = self.events, []
        return events
