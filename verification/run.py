"""Fly a flight with ``autopilot.core`` against ``sim`` in one process (no MAVLink).

Lockstep by construction: each control step reads the simulator's signal vector,
runs the controller and the sector monitor, and advances the physics one control
period. The controller is built from a :class:`ParamStore` (the airframe it is tuned
for); the simulator flies ``plant``, by default the same airframe, so that a plant with
perturbed physical parameters can be flown with the nominal controller.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from airframes import Airframe
from autopilot.core import FlightController, PositionSetpoint, SectorReport, VehicleState
from autopilot.flights import Flight, start_at_hover
from autopilot.params import ParamStore
from sim import DigitalEffects, Simulator, Wind
from sim.measurement import Y_BODY_RATE, Y_EULER, Y_POSITION, Y_VELOCITY

DIVERGED_ERROR_M = 50.0
"""A tracking error this large (or a non-finite state) ends the flight as diverged."""

DIVERGED_TILT_RAD = math.radians(85.0)


@dataclass
class Trace:
    """Time series of a flight, sampled every control step (reports every ``report_every``)."""

    t_s: list[float] = field(default_factory=list)
    zeta_ned_m: list[np.ndarray] = field(default_factory=list)       # true position
    zeta_s_ned_m: list[np.ndarray] = field(default_factory=list)     # raw setpoint
    zeta_d_ned_m: list[np.ndarray] = field(default_factory=list)     # conditioned setpoint
    psi_rad: list[float] = field(default_factory=list)
    psi_d_rad: list[float] = field(default_factory=list)
    report_t_s: list[float] = field(default_factory=list)
    reports: list[tuple[SectorReport, ...]] = field(default_factory=list)


@dataclass
class VerificationResult:
    airframe: Airframe          # the airframe the controller is tuned for (names, the paper's a)
    plant: Airframe             # the airframe the simulator flew (``airframe`` unless perturbed)
    flight: Flight
    effects: frozenset[str]
    seed: int
    sim_time_s: float
    wall_time_s: float
    stable: bool
    reports: tuple[SectorReport, ...]
    trace: Trace

    @property
    def tracking_error_m(self) -> np.ndarray:
        return np.linalg.norm(np.array(self.trace.zeta_d_ned_m) - np.array(self.trace.zeta_ned_m), axis=1)

    def tracking(self) -> dict[str, float]:
        e = self.tracking_error_m
        return {"rms_m": float(np.sqrt(np.mean(e**2))), "max_m": float(e.max()), "final_m": float(e[-1])}


def vehicle_state(y: list[float]) -> VehicleState:
    """The controller's input from a simulator signal vector (:meth:`Simulator.measured_signals`
    or :meth:`Simulator.true_signals`, laid out as in :mod:`sim.measurement`)."""
    return VehicleState(zeta_ned_m=np.array(y[Y_POSITION]), v_I_ned_m_s=np.array(y[Y_VELOCITY]),
                        eta_rad=np.array(y[Y_EULER]), w_frd_rad_s=np.array(y[Y_BODY_RATE]))


_ROLL, _PITCH, _YAW = range(Y_EULER.start, Y_EULER.stop)


def _diverged(position: list[float], roll: float, pitch: float, zeta_d: np.ndarray) -> bool:
    n, e, d = position
    n_d, e_d, d_d = zeta_d.tolist()
    distance = math.sqrt((n - n_d) ** 2 + (e - e_d) ** 2 + (d - d_d) ** 2)   # NaN if not finite
    return not distance <= DIVERGED_ERROR_M or max(abs(roll), abs(pitch)) > DIVERGED_TILT_RAD


def run_verification(airframe: Airframe, flight: Flight, effects: frozenset[str] = frozenset(),
                     seed: int = 0, params: ParamStore | None = None,
                     physics_rate_hz: float = 1000.0, report_every: int = 10,
                     plant: Airframe | None = None, wind: Wind = Wind(),
                     digital: DigitalEffects = DigitalEffects()) -> VerificationResult:
    """Fly ``flight`` from a hover at its start point; stop early if the vehicle diverges.

    The controller and the monitor come from ``params`` (default: ``airframe``'s defaults);
    the simulator flies ``plant`` (default: ``airframe``), e.g. a copy of ``airframe`` with
    other physical parameters (mass, inertia, tau, Kt), which the controller does not know.
    ``wind`` and ``digital`` are the magnitudes of the ``wind`` and digital effects
    (:class:`sim.Wind`, :class:`sim.DigitalEffects`).

    The loop reads the simulator's raw signal vectors (``measured_signals``,
    ``true_signals``) rather than :class:`sim.Measurement` objects: building those
    twice a step cost about as much as the compiled physics.
    """
    params = ParamStore(airframe) if params is None else params
    config = params.controller_config()
    Ts = config.Ts_s
    plant = airframe if plant is None else plant
    sim = Simulator(plant, effects=effects, seed=seed, physics_rate_hz=physics_rate_hz,
                    initial_position_ned_m=flight.start_ned_m, initial_yaw_rad=flight.start_yaw_rad,
                    start_hovering=True, wind=wind, digital=digital)
    fc = FlightController(config, zeta0_ned_m=flight.start_ned_m, psi0_rad=flight.start_yaw_rad)
    monitor = params.stability_monitor()
    start_at_hover(fc, monitor, vehicle_state(sim.measured_signals()[0]))
    gains = fc.gains
    trace = Trace()
    t_s, zeta, zeta_s_trace, zeta_d_trace = (trace.t_s, trace.zeta_ned_m, trace.zeta_s_ned_m,
                                             trace.zeta_d_ned_m)
    psi, psi_d = trace.psi_rad, trace.psi_d_rad
    steps = int(round(flight.duration_s / Ts))
    stable = True
    wall0 = time.perf_counter()
    for k in range(steps):
        zeta_s, psi_s = flight.setpoint(k * Ts)
        out = fc.step(vehicle_state(sim.measured_signals()[0]), PositionSetpoint(zeta_s, psi_s))
        monitor.update(out.signals)
        sim.advance(out.thrust_cmd_N, Ts)
        y = sim.true_signals()[0]
        time_s, position = sim.time_s, y[Y_POSITION]
        t_s.append(time_s)
        zeta.append(np.array(position))
        zeta_s_trace.append(zeta_s)
        zeta_d_trace.append(out.zeta_d_ned_m)
        psi.append(y[_YAW])
        psi_d.append(out.psi_d_rad)
        if k % report_every == 0 or k == steps - 1:
            trace.report_t_s.append(time_s)
            trace.reports.append(monitor.reports(gains))
        if _diverged(position, y[_ROLL], y[_PITCH], out.zeta_d_ned_m):
            stable = False
            break
    wall = time.perf_counter() - wall0
    return VerificationResult(airframe=airframe, plant=plant, flight=flight, effects=frozenset(effects),
                              seed=seed, sim_time_s=sim.time_s, wall_time_s=wall, stable=stable,
                              reports=monitor.reports(gains), trace=trace)
