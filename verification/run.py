"""Fly a flight with ``autopilot.core`` against ``sim`` in one process (no MAVLink).

Lockstep by construction: each control step reads the simulator's signal vector,
runs the controller and the sector monitor, and advances the physics one control
period. The controller is built from a :class:`ParamStore` (the airframe it is tuned
for); the simulator flies ``plant``, by default the same airframe, so that a plant with
perturbed physical parameters can be flown with the nominal controller.

The state source is ``ground-truth`` (the simulator's measured state: the truth with the
digital effects; the paper's Table II) or ``estimator``: the simulated sensors
(:mod:`sim.sensors`) sampled from the truth every control step feed
:mod:`autopilot.estimation`, which aligns on the ground before the flight, and the
controller flies the estimate (docs/verification.md, "Table II with the estimator").
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from airframes import Airframe
from autopilot.core import FlightController, PositionSetpoint, SectorReport, VehicleState
from autopilot.flights import Flight, start_at_hover
from autopilot.params import ParamStore
from sim import DigitalEffects, Simulator, Wind
from sim.measurement import Y_BODY_RATE, Y_EULER, Y_POSITION, Y_VELOCITY

from .schema import estimation_errors, wrap_rad

if TYPE_CHECKING:
    from sim.sensors import SensorParams

DIVERGED_ERROR_M = 50.0
"""A tracking error this large (or a non-finite state) ends the flight as diverged."""

DIVERGED_TILT_RAD = math.radians(85.0)

GROUND_TRUTH, ESTIMATOR = "ground-truth", "estimator"
STATE_SOURCES = (GROUND_TRUTH, ESTIMATOR)
"""The controller's state source (the autopilot's ``--state-source`` names)."""

STATE_EFFECTS = frozenset({"noise", "delay"})
"""Digital effects that act on the measured state only: with the estimator the controller
reads no measured state (the sensor models carry noise and latency), so they are refused.
``quantization`` still quantizes the motor commands, ``jitter`` delays them."""

ESTIMATOR_PARAMS = {"EKF2_HGT_REF": 0}
"""What the verification changes from the airframe's defaults with the estimator (when no
``params`` are given): the barometer as the height reference. The paper's flight hovers 1 to
2 m above the ground; with GNSS as the reference (PX4's default, EKF2_HGT_REF = 1) the height
follows the receiver's vertical wander (sigma 4.2 m, over a metre within the flight for most
seeds) and the vehicle flying the estimate touches the ground (docs/verification.md)."""

ALIGN_TIMEOUT_S = 60.0
"""The estimator must be ready (aligned and GNSS-aided) on the ground within this time."""

STATUS_EVERY_REPORTS = 5
"""With the estimator, :class:`EstimationTrace` keeps the estimator's full status (about
30 us to build) every this many reports: 0.5 s at 100 Hz with ``report_every`` 10."""

TAKEOFF_S = 10.0
"""With the estimator: from alignment to the flight's t = 0, the controller on the estimate
takes off from the ground below the start point and hovers there."""


class VerificationError(RuntimeError):
    """A verification flight that cannot start (the estimator never became ready)."""


@dataclass(frozen=True)
class SensorFailure:
    """A sensor failure injected over ``start_s <= t < stop_s`` of the flight's time:
    ``sensor`` one of gyro, accel, mag, baro, gps; ``failure`` a MAVLink FAILURE_TYPE
    (:mod:`sim.sensors`: FAILURE_OFF, FAILURE_STUCK, ...)."""

    sensor: str
    failure: int
    start_s: float
    stop_s: float = math.inf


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

    def record(self, time_s: float, y, zeta_s, out) -> None:
        """One control step: the true position and yaw of the signals ``y`` after it, the raw
        setpoint, and the conditioned setpoint of the controller's output ``out``."""
        self.t_s.append(time_s)
        self.zeta_ned_m.append(np.array(y[Y_POSITION]))
        self.zeta_s_ned_m.append(zeta_s)
        self.zeta_d_ned_m.append(out.zeta_d_ned_m)
        self.psi_rad.append(y[_YAW])
        self.psi_d_rad.append(out.psi_d_rad)


@dataclass
class EstimationTrace:
    """With the estimator: the estimate and the truth every control step of the flight (the
    times of :attr:`Trace.t_s`), the estimator's full status every few reports, and the run-up."""

    align_s: float                  # on the ground, from power-on until the estimator was ready
    takeoff_s: float                # from ready to the flight's t = 0 (take-off and hover)
    zeta_hat_ned_m: list = field(default_factory=list)
    v_hat_ned_m_s: list = field(default_factory=list)
    eta_hat_rad: list = field(default_factory=list)
    v_I_ned_m_s: list = field(default_factory=list)      # truth
    eta_rad: list = field(default_factory=list)          # truth
    gps_error_ned_m: list = field(default_factory=list)  # the receiver's own position error
    status_t_s: list = field(default_factory=list)       # flight time of each status
    statuses: list = field(default_factory=list)         # EstimatorStatus every few reports
    landed_s: float = 0.0                                # flight time spent on the ground
    gyro_bias_error_rad_s: tuple = (math.nan,) * 3       # estimate - truth at the end
    accel_bias_error_m_s2: tuple = (math.nan,) * 3

    def status_at(self, t_s: float):
        """The recorded EstimatorStatus nearest the flight time ``t_s``."""
        return self.statuses[int(np.argmin(np.abs(np.array(self.status_t_s) - t_s)))]

    def errors(self, true_position: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Estimate minus truth per step: position (m), velocity (m/s), Euler angles (rad,
        wrapped), each (n, 3) in NED / roll-pitch-yaw."""
        n = len(self.zeta_hat_ned_m)
        return (np.array(self.zeta_hat_ned_m) - np.asarray(true_position)[:n],
                np.array(self.v_hat_ned_m_s) - np.array(self.v_I_ned_m_s),
                wrap_rad(np.array(self.eta_hat_rad) - np.array(self.eta_rad)))

    def summary(self, true_position: np.ndarray) -> dict:
        """RMS and maximum absolute error per state and axis, the norms, and the final bias errors."""
        out = {"align_s": self.align_s, "takeoff_s": self.takeoff_s, "landed_s": self.landed_s,
               **estimation_errors(*self.errors(true_position))}
        out["gyro_bias_error_rad_s"] = list(self.gyro_bias_error_rad_s)
        out["accel_bias_error_m_s2"] = list(self.accel_bias_error_m_s2)
        return out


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
    state_source: str = GROUND_TRUTH
    estimation: EstimationTrace | None = None     # with the estimator

    @property
    def preflight_s(self) -> float:
        """Simulated time before the flight's t = 0 (the estimator's alignment and take-off)."""
        e = self.estimation
        return 0.0 if e is None else e.align_s + e.takeoff_s

    @property
    def real_time_ratio(self) -> float:
        """Simulated seconds (run-up included) per wall second."""
        total = self.sim_time_s + self.preflight_s
        return total / self.wall_time_s if self.wall_time_s > 0 else math.inf

    def estimation_errors(self) -> dict | None:
        """The estimation error per state against the truth (None on the ground truth)."""
        if self.estimation is None:
            return None
        return self.estimation.summary(np.array(self.trace.zeta_ned_m))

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
                     digital: DigitalEffects = DigitalEffects(), state_source: str = GROUND_TRUTH,
                     sensors: SensorParams | None = None,
                     sensor_failures: Sequence[SensorFailure] = ()) -> VerificationResult:
    """Fly ``flight`` from a hover at its start point; stop early if the vehicle diverges.

    The controller and the monitor come from ``params`` (default: ``airframe``'s defaults);
    the simulator flies ``plant`` (default: ``airframe``), e.g. a copy of ``airframe`` with
    other physical parameters (mass, inertia, tau, Kt), which the controller does not know.
    ``wind`` and ``digital`` are the magnitudes of the ``wind`` and digital effects
    (:class:`sim.Wind`, :class:`sim.DigitalEffects`).

    The loop reads the simulator's raw signal vectors (``measured_signals``,
    ``true_signals``) rather than :class:`sim.Measurement` objects: building those
    twice a step cost about as much as the compiled physics.

    ``state_source``: ``ground-truth`` (the simulator's measured state) or ``estimator``
    (:func:`_fly_on_estimator`: ``sensors``, default ``SensorParams()``, feed the EKF,
    which aligns on the ground first; ``sensor_failures`` are injected in flight time;
    without ``params``, the airframe's defaults with :data:`ESTIMATOR_PARAMS`).
    """
    if state_source not in STATE_SOURCES:
        raise ValueError(f"unknown state source {state_source!r}; valid: {', '.join(STATE_SOURCES)}")
    if params is None:
        params = ParamStore(airframe)
        if state_source == ESTIMATOR:
            for name, value in ESTIMATOR_PARAMS.items():
                params.set(name, value)
    plant = airframe if plant is None else plant
    if state_source == ESTIMATOR:
        return _fly_on_estimator(airframe, flight, frozenset(effects), seed, params, physics_rate_hz,
                                 report_every, plant, wind, digital, sensors, tuple(sensor_failures))
    if sensors is not None or sensor_failures:
        raise ValueError("sensors and sensor_failures need state_source='estimator'")
    config = params.controller_config()
    Ts = config.Ts_s
    sim = Simulator(plant, effects=effects, seed=seed, physics_rate_hz=physics_rate_hz,
                    initial_position_ned_m=flight.start_ned_m, initial_yaw_rad=flight.start_yaw_rad,
                    start_hovering=True, wind=wind, digital=digital)
    fc = FlightController(config, zeta0_ned_m=flight.start_ned_m, psi0_rad=flight.start_yaw_rad)
    monitor = params.stability_monitor()
    start_at_hover(fc, monitor, vehicle_state(sim.measured_signals()[0]))
    gains = fc.gains
    trace = Trace()
    record = trace.record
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
        record(time_s, y, zeta_s, out)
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


SENSOR_NAMES = ("gyro", "accel", "mag", "baro", "gps")


def _check_estimator_inputs(effects: frozenset[str], failures: tuple[SensorFailure, ...]) -> None:
    refused = sorted(effects & STATE_EFFECTS)
    if refused:
        raise ValueError(f"effect{'s' if len(refused) > 1 else ''} {', '.join(refused)} "
                         f"act{'' if len(refused) > 1 else 's'} on the measured state, which the "
                         "estimator does not read (its sensor models carry the noise and latency); "
                         "use them with the ground-truth state source")
    for f in failures:
        if f.sensor not in SENSOR_NAMES:
            raise ValueError(f"unknown sensor {f.sensor!r} in a sensor failure; valid: "
                             f"{', '.join(SENSOR_NAMES)}")
        if not 0.0 <= f.start_s < f.stop_s:
            raise ValueError(f"sensor failure of {f.sensor}: needs 0 <= start_s < stop_s, got "
                             f"{f.start_s} .. {f.stop_s}")


def _fly_on_estimator(airframe: Airframe, flight: Flight, effects: frozenset[str], seed: int,
                      params: ParamStore, physics_rate_hz: float, report_every: int, plant: Airframe,
                      wind: Wind, digital: DigitalEffects, sensor_params: SensorParams | None,
                      failures: tuple[SensorFailure, ...]) -> VerificationResult:
    """The flight with the estimator as the state source.

    1. Alignment: the vehicle stands on the ground below the flight's start point, rotors
       stopped; the sensors (IMU every control step, magnetometer and barometer at 50 Hz,
       GPS at 5 Hz and 110 ms late: ``SensorParams``) are sampled from the truth each
       step and fed to the estimator until it is ready (tilt and heading aligned, GNSS
       checks passed for EKF2_REQ_GPS_H): about 10.1 s with the default sensors.
    2. Take-off: the controller, reset on the ground, flies the estimate to the flight's
       first setpoint and hovers there for :data:`TAKEOFF_S` in all.
    3. The flight: t = 0 here, the sector monitor emptied; each step the controller flies
       the estimate, the physics advances one control period, and the sensors sample the
       new truth. The trace holds the truth; :class:`EstimationTrace` the estimate.
    """
    from dataclasses import replace

    from autopilot.estimation import Estimator, EstimatorConfig
    from sim.sensors import FAILURE_OK, SensorParams, Sensors
    from sim.state import N_ROTORS

    _check_estimator_inputs(effects, failures)
    config = params.controller_config()
    Ts = config.Ts_s
    north, east, _ = flight.start_ned_m
    sim = Simulator(plant, effects=effects, seed=seed, physics_rate_hz=physics_rate_hz,
                    initial_position_ned_m=(north, east, 0.0), initial_yaw_rad=flight.start_yaw_rad,
                    start_hovering=False, wind=wind, digital=digital)
    sensors = Sensors(SensorParams() if sensor_params is None else sensor_params, seed=seed,
                      imu_period_s=Ts)
    # the declination at home, as PX4's EKF2_DECL_TYPE geo lookup gives it
    est = Estimator(replace(params.build(EstimatorConfig), mag_decl_deg=sensors.declination_deg),
                    initial_height_m=0.0)
    estimator_step, sample, true_signals = est.step, sensors.sample, sim.true_signals
    failed_units = {f.sensor: getattr(sensors, f.sensor) for f in failures}

    def sense():
        t = sim.time_s
        y = true_signals()[0]
        r = sample(t, y)
        baro = r.baro
        return y, estimator_step(t, r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss,
                                 None if baro is None else baro.pressure_alt_m, r.gps)

    wall0 = time.perf_counter()
    stopped = [0.0] * N_ROTORS
    y, state = sense()
    while not est.ready:
        if sim.time_s >= ALIGN_TIMEOUT_S:
            raise VerificationError(f"the estimator was not ready after {ALIGN_TIMEOUT_S:g} s on the "
                                    f"ground: {est.reason}")
        sim.advance(stopped, Ts)
        y, state = sense()
    align_s = sim.time_s

    fc = FlightController(config, zeta0_ned_m=flight.start_ned_m, psi0_rad=flight.start_yaw_rad)
    fc.reset(state, rotor_thrust_N=0.0)
    start = PositionSetpoint(*flight.setpoint(0.0))
    for _ in range(int(round(TAKEOFF_S / Ts))):
        out = fc.step(state, start)
        sim.advance(out.thrust_cmd_N, Ts)
        y, state = sense()
    t0 = sim.time_s
    monitor = params.stability_monitor()
    monitor.reset()
    gains = fc.gains
    trace = Trace()
    etrace = EstimationTrace(align_s=align_s, takeoff_s=t0 - align_s)
    record = trace.record
    zeta_hat, v_hat, eta_hat = etrace.zeta_hat_ned_m, etrace.v_hat_ned_m_s, etrace.eta_hat_rad
    v_true, eta_true, gps_error = etrace.v_I_ned_m_s, etrace.eta_rad, etrace.gps_error_ned_m
    gps = sensors.gps
    steps = int(round(flight.duration_s / Ts))
    stable = True
    time_s = 0.0
    landed = 0
    for k in range(steps):
        zeta_s, psi_s = flight.setpoint(k * Ts)
        out = fc.step(state, PositionSetpoint(zeta_s, psi_s))
        monitor.update(out.signals)
        sim.advance(out.thrust_cmd_N, Ts)
        time_s = (k + 1) * Ts
        if failures:
            modes = dict.fromkeys(failed_units, FAILURE_OK)
            for f in failures:
                if f.start_s <= time_s < f.stop_s:
                    modes[f.sensor] = f.failure
            for name, mode in modes.items():
                failed_units[name].failure = mode
        y, state = sense()
        if sim.landed:
            landed += 1
        position = y[Y_POSITION]
        record(time_s, y, zeta_s, out)
        zeta_hat.append(state.zeta_ned_m)
        v_hat.append(state.v_I_ned_m_s)
        eta_hat.append(state.eta_rad)
        v_true.append(y[Y_VELOCITY])
        eta_true.append(y[Y_EULER])
        gps_error.append(gps.position_error_ned_m)
        if k % report_every == 0 or k == steps - 1:
            trace.report_t_s.append(time_s)
            trace.reports.append(monitor.reports(gains))
            if k % (report_every * STATUS_EVERY_REPORTS) == 0 or k == steps - 1:
                etrace.status_t_s.append(time_s)
                etrace.statuses.append(est.status())
        if _diverged(position, y[_ROLL], y[_PITCH], out.zeta_d_ned_m):
            stable = False
            break
    wall = time.perf_counter() - wall0
    status = est.status()
    etrace.landed_s = landed * Ts
    etrace.gyro_bias_error_rad_s = tuple(np.subtract(status.gyro_bias_rad_s, sensors.gyro.bias).tolist())
    etrace.accel_bias_error_m_s2 = tuple(np.subtract(status.accel_bias_m_s2, sensors.accel.bias).tolist())
    return VerificationResult(airframe=airframe, plant=plant, flight=flight, effects=effects, seed=seed,
                              sim_time_s=time_s, wall_time_s=wall, stable=stable,
                              reports=monitor.reports(gains), trace=trace, state_source=ESTIMATOR,
                              estimation=etrace)
