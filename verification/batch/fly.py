"""Fly many verification flights at once: :func:`fly_batch`.

Each vehicle is what :func:`verification.run.run_verification` takes: a controller
(``params``, a :class:`~autopilot.params.ParamStore`), a plant (an
:class:`~airframes.Airframe` for the simulator), a seed, and here also its wind. All the
vehicles of a batch fly the same flight with the same effects at the same rates. The result
of each is the one run_verification gives for the same inputs (tests/verification/test_batch.py
states and checks the tolerance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from airframes import Airframe
from autopilot.core import Loop, SectorEstimate, SectorReport, Status, corollary1
from autopilot.core.conditioning import SecondOrderFilter
from autopilot.core.lead import LeadCompensator
from autopilot.core.mixer import Mixer
from autopilot.flights import Flight
from autopilot.params import ParamStore
from sim import DigitalEffects, Simulator, Wind
from sim.measurement import N_SIGNALS, N_Y
from sim.digital import digital_params
from sim.params import (N_C, P_DELTA, P_G, P_IXX, P_IYY, P_IZZ, P_KT, P_M, P_TAU, P_TMAX,
                        make_params)
from sim.state import N_ROTORS, N_X
from sim.wind import initial_gust

from ._jit import AVAILABLE
from .layout import (B_P, B_X, BLOCK_ROWS, LANES, C_EPS, C_FORGET, C_G, C_HOVER, C_IX, C_IY, C_IZ, C_K_ETA, C_K_VI, C_K_YW,
                     C_K_ZETA, C_LEAD_A1, C_LEAD_B0, C_LEAD_B1, C_LEAD_ON, C_M, C_MIX, C_PF,
                     C_TILT_FLOOR, C_TILT_MAX, C_TMAX, C_V_MAX, C_YF, N_CONST, N_MEASURED,
                     N_STATE, S_DIVERGED, S_E2, S_EFINAL, S_EMAX, S_LU, S_LY, S_NE, S_PFV,
                     S_PSI_CONT, S_PSI_PREV, S_RL, S_T_END, S_TV, S_TVW, S_XX, S_XXW, S_YFV, S_YX,
                     S_YXW)

CHUNK_STEPS = 500
"""Control steps per kernel call when random streams (wind with aerodynamics, noise, jitter)
are drawn between calls."""


@dataclass(frozen=True)
class BatchVehicle:
    """One flight of a batch: run_verification's ``params``, ``plant``, ``seed``, ``wind`` and
    ``digital`` (the magnitudes of the digital effects)."""

    params: ParamStore
    plant: Airframe
    seed: int = 0
    wind: Wind = field(default_factory=Wind)
    digital: DigitalEffects = field(default_factory=DigitalEffects)


@dataclass(frozen=True)
class BatchFlight:
    """A vehicle's result: what run_verification reports, and when each loop first violated."""

    reports: tuple[SectorReport, ...]           # the monitor's final reports, Loop order
    windowed_status: tuple[Status, ...]         # Corollary 1 for a_windowed at the end
    first_violation_s: tuple[float | None, ...]           # cumulative verdict, None: never
    first_windowed_violation_s: tuple[float | None, ...]  # windowed estimate, None: never
    stable: bool
    sim_time_s: float
    tracking: dict[str, float]                  # rms_m, max_m, final_m of |zeta_d - zeta|


class BatchError(ValueError):
    """Vehicles that cannot fly in one batch (e.g. different control rates)."""


@lru_cache(maxsize=64)
def _filter_coefficients(w_f_rad_s: float, Ts_s: float) -> tuple[float, ...]:
    """a00, a01, a10, a11, b0, b1 of autopilot.core's SecondOrderFilter, read through its
    public interface (value, rate, update: each probe gives one coefficient exactly)."""
    f = SecondOrderFilter(w_f_rad_s, Ts_s, 0.0)
    out = []
    for value, rate, u in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)):
        f.value, f.rate = value, rate
        out.append((f.update(u), f.rate))
    (a00, a10), (a01, a11), (b0, b1) = out
    return a00, a01, a10, a11, b0, b1


@lru_cache(maxsize=64)
def _lead_coefficients(tau_s: float, T_s: float, Ts_s: float) -> tuple[float, float, float]:
    lead = LeadCompensator(tau_s, T_s, Ts_s)
    return lead.b0, lead.b1, lead.a1


@lru_cache(maxsize=64)
def _mixer_inverse(delta_m: float, Kt_m: float) -> tuple[float, ...]:
    return tuple(c for row in Mixer(delta_m, Kt_m).inverse for c in row)


def _constants(params: ParamStore) -> np.ndarray:
    """The column of C for one controller (layout.C_*)."""
    config = params.controller_config()
    monitor = params.stability_monitor()
    col = np.zeros(N_CONST)
    col[C_K_YW], col[C_K_ETA], col[C_K_VI], col[C_K_ZETA] = (config.k_yw, config.k_eta,
                                                            config.k_vI, config.k_zeta)
    col[C_V_MAX] = config.v_max_m_s
    col[C_PF:C_PF + 6] = _filter_coefficients(config.w_f_rad_s, config.Ts_s)
    col[C_YF:C_YF + 6] = _filter_coefficients(config.w_f_yaw_rad_s, config.Ts_s)
    col[C_M], col[C_G], col[C_HOVER] = config.m_kg, config.g_m_s2, config.hover_thrust_N
    col[C_TILT_MAX] = config.tilt_max_rad
    col[C_TILT_FLOOR] = math.cos(config.tilt_max_rad) ** 2      # as force_to_attitude computes it
    col[C_IX], col[C_IY], col[C_IZ] = (float(i) for i in config.I_b_kg_m2)
    col[C_MIX:C_MIX + 16] = _mixer_inverse(config.delta_m, config.Kt_m)
    if config.lead_enabled:
        col[C_LEAD_B0], col[C_LEAD_B1], col[C_LEAD_A1] = _lead_coefficients(
            config.tau_s, config.lead_T_s, config.Ts_s)
        col[C_LEAD_ON] = 1.0
    col[C_TMAX] = config.Tmax_N
    for loop in Loop:
        col[C_EPS + loop] = monitor.loops[loop].eps_min
    col[C_FORGET] = monitor.loops[Loop.ANGULAR_MOMENTUM].forget
    return col


class _Streams:
    """A vehicle's random streams, drawn exactly as sim.Simulator draws them for its seed."""

    def __init__(self, seed: int, effects: frozenset, wind: Wind, aero: bool, jitter_codes: int):
        self.jitter_codes = jitter_codes       # n_late is uniform in 0 .. jitter_codes - 1
        wind_ss, noise_ss, jitter_ss = np.random.SeedSequence(seed).spawn(3)
        self.wind_rng = np.random.default_rng(wind_ss) if "wind" in effects and aero else None
        self.gust = initial_gust(wind, self.wind_rng) if self.wind_rng is not None else [0.0] * 3
        self.noise_rng = np.random.default_rng(noise_ss) if "noise" in effects else None
        if self.noise_rng is not None:
            self.noise_rng.standard_normal(N_SIGNALS)        # the initial sample's
        self.jitter_rng = np.random.default_rng(jitter_ss) if "jitter" in effects else None


def fly_batch(airframe: Airframe, flight: Flight, vehicles: list[BatchVehicle],
              effects: frozenset[str] = frozenset(), physics_rate_hz: float = 1000.0
              ) -> list[BatchFlight]:
    """Fly ``flight`` with every vehicle from a hover at its start point, as run_verification
    flies one (``airframe`` is the nominal one). The vehicles must share the control period
    and, with the ``delay`` effect, the delay."""
    if not AVAILABLE:
        raise BatchError("the batch kernel needs numba")
    from .kernel import F_AERO, F_CORRUPT, F_QUANTIZE, run_steps

    if not vehicles:
        return []
    effects = frozenset(effects)
    configs = [v.params.controller_config() for v in vehicles]
    Ts = configs[0].Ts_s
    if any(c.Ts_s != Ts for c in configs):
        raise BatchError("the vehicles of a batch must share the control period Ts")
    N = len(vehicles)
    aero = bool(effects & {"flapping", "drag"})
    corrupt = bool(effects & {"noise", "quantization"})
    delays = {v.digital.delay_samples if "delay" in effects else 0 for v in vehicles}
    if len(delays) > 1:
        raise BatchError("the vehicles of a batch must share the measurement delay")
    delay = delays.pop()
    flags = (F_AERO if aero else 0) | (F_QUANTIZE if "quantization" in effects else 0) | \
        (F_CORRUPT if corrupt else 0)

    n = round(Ts * physics_rate_hz)
    if n < 1 or abs(n - Ts * physics_rate_hz) > 1e-6:
        raise BatchError(f"Ts = {Ts} s is not a whole number of physics steps at {physics_rate_hz} Hz")
    M = -(-N // LANES) * LANES                 # padded to whole blocks of the fast path
    C = np.empty((N_CONST, M))
    S = np.zeros((N_STATE, M))
    X0 = np.empty((M, N_X))
    P, D = [], []
    cmd = np.empty((M, N_C))
    landed = np.zeros(M, dtype=np.bool_)
    active = np.array([v < N for v in range(M)], dtype=np.bool_)
    gust = np.zeros((M, 3))
    hist = np.zeros((delay + 1, N_MEASURED, M))
    streams = []
    for v in range(N):
        vehicle = vehicles[v]
        C[:, v] = _constants(vehicle.params)
        sim = Simulator(vehicle.plant, effects=effects, seed=vehicle.seed,
                        physics_rate_hz=physics_rate_hz, initial_position_ned_m=flight.start_ned_m,
                        initial_yaw_rad=flight.start_yaw_rad, start_hovering=True,
                        digital=vehicle.digital, wind=vehicle.wind)
        state = sim.state
        X0[v] = state.pack()
        landed[v] = state.landed
        cmd[v] = state.thrust_N * (N_C // N_ROTORS)
        P.append(make_params(vehicle.plant, effects, vehicle.wind, 1.0 / physics_rate_hz))
        D.append(digital_params(vehicle.digital, effects))
        s0 = sim.measured_signals()[0]
        hist[0, :, v] = s0[:N_MEASURED]
        streams.append(_Streams(vehicle.seed, effects, vehicle.wind, aero,
                                math.floor(vehicle.digital.jitter_max_fraction * n) + 1))
        gust[v] = streams[-1].gust
        # start_at_hover: the conditioned setpoint at rest on the measured pose, the lead in
        # steady state at the controller's m g / 4
        zeta, psi = s0[0:3], s0[8]
        S[S_RL:S_RL + 3, v] = zeta
        S[S_PFV:S_PFV + 3, v] = zeta
        S[S_YFV, v] = psi
        S[S_LU:S_LU + 4, v] = S[S_LY:S_LY + 4, v] = configs[v].hover_thrust_N / 4
        S[S_PSI_PREV, v] = S[S_PSI_CONT, v] = psi
    for v in range(N, M):                       # padding lanes: copies of the last vehicle
        C[:, v], S[:, v], X0[v], cmd[v], hist[:, :, v] = C[:, N - 1], S[:, N - 1], X0[N - 1], \
            cmd[N - 1], hist[:, :, N - 1]
        P.append(P[-1])
        D.append(D[-1])
    S[S_TV:S_TV + 4] = S[S_TVW:S_TVW + 4] = np.nan
    S[S_EMAX] = -np.inf
    P, D = np.array(P), np.array(D)
    B = _block_buffer(X0, P)
    cmd0 = cmd.copy()

    dt = 1.0 / physics_rate_hz
    steps = int(round(flight.duration_s / Ts))
    setpoints = [flight.setpoint(k * Ts) for k in range(steps)]
    zs = np.array([np.asarray(z, dtype=float) for z, _ in setpoints]).reshape(steps, 3)
    psis = np.array([float(p) for _, p in setpoints])

    random = any(s.wind_rng is not None or s.noise_rng is not None or s.jitter_rng is not None
                 for s in streams)
    chunk = CHUNK_STEPS if random else max(steps, 1)
    zd = np.zeros((3, M))
    blocks = np.zeros(M // LANES, dtype=np.bool_)
    x1 = np.zeros(N_X)
    y1 = np.zeros(2 * N_Y)
    Y = np.zeros((M, 2 * N_Y))
    calm = np.zeros(max(3 * n, N_SIGNALS))
    for k0 in range(0, steps, chunk):
        k1 = min(k0 + chunk, steps)
        m = k1 - k0
        wind_noise = np.zeros((M, 3 * n * m if aero else 0))
        normal = np.zeros((M, N_SIGNALS * m if corrupt else 0))
        n_late = np.zeros((M, m), dtype=np.int64)
        for v, s in enumerate(streams):
            if s.wind_rng is not None:
                wind_noise[v] = s.wind_rng.standard_normal(3 * n * m)
            if s.noise_rng is not None:
                normal[v] = s.noise_rng.standard_normal(N_SIGNALS * m)
            if s.jitter_rng is not None:
                n_late[v] = (s.jitter_rng.random(m) * s.jitter_codes).astype(np.int64)
        flying = run_steps(k0, k1, Ts, n, dt, delay, flags, zs, psis, C, S, B, X0, landed, active,
                           cmd, cmd0, P, D, gust, wind_noise, normal, n_late, hist, zd, blocks,
                           x1, y1, Y, calm)
        if flying == 0:
            break
    return [_result(C, S, v, Ts) for v in range(N)]


def _block_buffer(X0: np.ndarray, P: np.ndarray) -> np.ndarray:
    """The fast path's block buffer (layout.B_*): each vehicle's state and plant constants."""
    M = len(X0)
    B = np.zeros((M // LANES, BLOCK_ROWS, LANES))
    lanes = np.arange(M) % LANES
    blocks = np.arange(M) // LANES
    B[blocks, B_X:B_X + N_X, lanes] = X0
    plant = P[:, [P_M, P_G, P_IXX, P_IYY, P_IZZ, P_DELTA, P_KT, P_TAU, P_TMAX]]
    B[blocks, B_P:B_P + plant.shape[1], lanes] = plant
    return B.reshape(-1)


def _result(C: np.ndarray, S: np.ndarray, v: int, Ts: float) -> BatchFlight:
    gains = (C[C_K_YW, v], C[C_K_ETA, v], C[C_K_VI, v], C[C_K_ZETA, v])
    reports, windowed = [], []
    for loop in Loop:
        estimate = SectorEstimate(loop, C[C_EPS + loop, v], Ts, 1.0)
        estimate.yx, estimate.xx = float(S[S_YX + loop, v]), float(S[S_XX + loop, v])
        estimate.yx_w, estimate.xx_w = float(S[S_YXW + loop, v]), float(S[S_XXW + loop, v])
        report = estimate.report(float(gains[loop]))
        reports.append(report)
        windowed.append(corollary1(report.k, report.a_windowed))
    count = S[S_NE, v]
    return BatchFlight(
        reports=tuple(reports), windowed_status=tuple(windowed),
        first_violation_s=tuple(_time(S[S_TV + loop, v]) for loop in Loop),
        first_windowed_violation_s=tuple(_time(S[S_TVW + loop, v]) for loop in Loop),
        stable=bool(S[S_DIVERGED, v] == 0.0), sim_time_s=float(S[S_T_END, v]),
        tracking={"rms_m": float(math.sqrt(S[S_E2, v] / count)), "max_m": float(S[S_EMAX, v]),
                  "final_m": float(S[S_EFINAL, v])})


def _time(t: float) -> float | None:
    return None if math.isnan(t) else float(t)


def fly_alone(airframe: Airframe, flight: Flight, vehicle: BatchVehicle,
              effects: frozenset[str] = frozenset(), physics_rate_hz: float = 1000.0) -> BatchFlight:
    """The same result from the single-vehicle path, :func:`verification.run.run_verification`
    (a report every step, for the times of the first violations): for a machine without numba."""
    from verification.run import run_verification

    r = run_verification(airframe, flight, frozenset(effects), seed=vehicle.seed, params=vehicle.params,
                         physics_rate_hz=physics_rate_hz, report_every=1, plant=vehicle.plant,
                         wind=vehicle.wind, digital=vehicle.digital)
    first, first_windowed = [None] * 4, [None] * 4
    for t, reports in zip(r.trace.report_t_s, r.trace.reports):
        for report in reports:
            if first[report.loop] is None and report.status is Status.VIOLATED:
                first[report.loop] = t
            if first_windowed[report.loop] is None and \
                    corollary1(report.k, report.a_windowed) is Status.VIOLATED:
                first_windowed[report.loop] = t
    return BatchFlight(reports=r.reports, windowed_status=tuple(corollary1(x.k, x.a_windowed)
                                                                for x in r.reports),
                       first_violation_s=tuple(first), first_windowed_violation_s=tuple(first_windowed),
                       stable=r.stable, sim_time_s=r.sim_time_s, tracking=r.tracking())
