"""Fly a flight with ``autopilot.core`` against ``sim`` in one process."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from airframes import Airframe
from autopilot.core import FlightController, Loop, PositionSetpoint, SectorReport, VehicleState
from autopilot.params import ParamStore
from sim import Simulator

from autopilot.flights import Flight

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
    airframe: Airframe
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


def _state(m) -> VehicleState:
    return VehicleState(zeta_ned_m=np.asarray(m.position_ned_m, dtype=float),
                        v_I_ned_m_s=np.asarray(m.velocity_ned_m_s, dtype=float),
                        eta_rad=np.asarray(m.euler_rad, dtype=float),
                        w_frd_rad_s=np.asarray(m.body_rate_frd_rad_s, dtype=float))


def _diverged(position: np.ndarray, euler_rad, zeta_d: np.ndarray) -> bool:
    error = position - zeta_d
    distance = math.sqrt(float(error @ error))      # NaN if the state is not finite
    return (not distance <= DIVERGED_ERROR_M
            or max(abs(euler_rad[0]), abs(euler_rad[1])) > DIVERGED_TILT_RAD)


def run_verification(airframe: Airframe, flight: Flight, effects: frozenset[str] = frozenset(),
                     seed: int = 0, params: ParamStore | None = None,
                     physics_rate_hz: float = 1000.0, report_every: int = 10) -> VerificationResult:
    """Fly ``flight`` from a hover at its start point; stop early if the vehicle diverges."""
    params = params or ParamStore(airframe)
    config = params.controller_config()
    Ts = config.Ts_s
    sim = Simulator(airframe, effects=effects, seed=seed, physics_rate_hz=physics_rate_hz,
                    initial_position_ned_m=flight.start_ned_m, initial_yaw_rad=flight.start_yaw_rad,
                    start_hovering=True)
    fc = FlightController(config, zeta0_ned_m=flight.start_ned_m, psi0_rad=flight.start_yaw_rad)
    fc.reset(_state(sim.measure()), rotor_thrust_N=config.hover_thrust_N / 4)
    monitor = params.stability_monitor()
    gains = fc.gains
    trace = Trace()
    steps = int(round(flight.duration_s / Ts))
    stable = True
    wall0 = time.perf_counter()
    for k in range(steps):
        t = k * Ts
        zeta_s, psi_s = flight.setpoint(t)
        out = fc.step(_state(sim.measure()), PositionSetpoint(zeta_s, psi_s))
        monitor.update(out.signals)
        sim.advance(out.thrust_cmd_N, Ts)
        truth = sim.truth()
        position = np.asarray(truth.position_ned_m, dtype=float)
        trace.t_s.append(truth.time_s)
        trace.zeta_ned_m.append(position)
        trace.zeta_s_ned_m.append(zeta_s)
        trace.zeta_d_ned_m.append(out.zeta_d_ned_m)
        trace.psi_rad.append(float(truth.euler_rad[2]))
        trace.psi_d_rad.append(out.psi_d_rad)
        if k % report_every == 0 or k == steps - 1:
            trace.report_t_s.append(truth.time_s)
            trace.reports.append(monitor.reports(gains))
        if _diverged(position, truth.euler_rad, out.zeta_d_ned_m):
            stable = False
            break
    wall = time.perf_counter() - wall0
    return VerificationResult(airframe=airframe, flight=flight, effects=frozenset(effects), seed=seed,
                              sim_time_s=sim.time_s, wall_time_s=wall, stable=stable,
                              reports=monitor.reports(gains), trace=trace)


PAPER_A = {Loop.ANGULAR_MOMENTUM: "a_yw", Loop.ATTITUDE: "a_eta", Loop.VELOCITY: "a_vI",
           Loop.POSITION: "a_zeta"}


def paper_a(airframe: Airframe, loop: Loop) -> float | None:
    return getattr(airframe.paper, PAPER_A[loop])
