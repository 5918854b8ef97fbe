"""Sensor models driven by the simulator's truth: gyro, accelerometer, magnetometer,
barometer and GPS, as a flight controller's drivers would deliver them.

Each model takes the exact signals of :meth:`sim.Simulator.true_signals` and the
simulation time, and returns plain numbers (tuples of floats) or ``None`` when it
has no new sample. Every constant is a field of one frozen dataclass per sensor,
with the default of a real part (sources in ``docs/estimation.md``):

- :class:`GyroParams`, :class:`AccelParams`: an ICM-20602-class IMU (TDK DS-000176
  noise densities), with the turn-on bias and Gauss-Markov bias drift of Gazebo's
  ADIS16448 constants (PX4-SITL_gazebo ``gazebo_imu_plugin.h``).
- :class:`MagParams`: an HMC5883L-class magnetometer (2 mG noise floor) in the World
  Magnetic Model's earth field at the home position (``pygeomag``, WMM2025).
- :class:`BaroParams`: an MS5611-class barometer (0.012 mbar at OSR 4096) on the ISA
  model of :func:`sim.atmosphere.isa_baro`, with a slow Gauss-Markov drift.
- :class:`GpsParams`: a u-blox M8-class receiver: 5 Hz, 110 ms latency, a
  Gauss-Markov position error sized to the 2.5 m CEP, white velocity noise.

Randomness: one pair of numpy Generator streams per sensor (noise, failures), spawned
from the simulator's seed with spawn keys that the simulator's own streams do not use,
so a run is reproducible and switching a failure on never shifts another sensor's
noise. :meth:`SensorParams.ideal` gives exact sensors (no noise, bias, drift or
latency) for tests and for reproducing the paper's Table II.

Failures: each sensor has a ``failure`` attribute taking a MAVLink ``FAILURE_TYPE``
number (the failure-injection work sets it from MAV_CMD_INJECT_FAILURE): OK, OFF (no
data), STUCK (the last good value repeated), GARBAGE (uniform random values over the
sensor's range), WRONG (``wrong_scale * value + wrong_offset``), SLOW (one sample in
``FailureEffects.slow_factor``), DELAYED (``FailureEffects.delayed_s`` more latency),
INTERMITTENT (each sample dropped with probability ``FailureEffects.drop_probability``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np
from pymavlink.dialects.v20 import common as mavlink

from mavkit.failures import (DELAYED as FAILURE_DELAYED, GARBAGE as FAILURE_GARBAGE,
                             INTERMITTENT as FAILURE_INTERMITTENT, OFF as FAILURE_OFF,
                             OK as FAILURE_OK, SLOW as FAILURE_SLOW, STUCK as FAILURE_STUCK,
                             WRONG as FAILURE_WRONG)
from mavkit.geo import PX4_SITL_HOME
from mavkit.geomag import earth_field_ned_gauss

from .atmosphere import isa_altitude_m, isa_baro
from .attitude import ned_to_body
from .measurement import YF, YP, YQ, YV, YW
from .streams import NormalList

__all__ = ["FAILURE_OK", "FAILURE_OFF", "FAILURE_STUCK", "FAILURE_GARBAGE", "FAILURE_WRONG",
           "FAILURE_SLOW", "FAILURE_DELAYED", "FAILURE_INTERMITTENT", "GyroParams", "AccelParams",
           "MagParams", "BaroParams", "GpsParams", "FailureEffects", "SensorParams", "BaroReading",
           "GpsReading", "SensorReadings", "Sensors", "earth_field_ned_gauss", "isa_altitude_m",
           "GPS_FIX_NONE", "GPS_FIX_3D", "GPS_MIN_SATELLITES"]

_FAILURE_TYPES = range(FAILURE_OK, FAILURE_INTERMITTENT + 1)

GPS_FIX_NONE = 0
"""The fix type without a fix, 0 as PX4's ``sensor_gps_sim`` (MAVLink's GPS_FIX_TYPE 0 and 1
both mean no position)."""
GPS_FIX_3D = mavlink.GPS_FIX_TYPE_3D_FIX
GPS_MIN_SATELLITES = 4
"""Fewer satellites used than this: no fix (PX4 ``sensor_gps_sim``)."""
GPS_NO_FIX_ACCURACY_M = 100.0
"""eph, epv and speed accuracy reported without a fix (PX4 ``sensor_gps_sim``)."""

BARO_TEMPERATURE_RANGE_DEGC = (-40.0, 85.0)
"""The barometer's temperature range (GARBAGE draws from it)."""

_G = 9.80665
_SENSOR_SPAWN_KEY = 16
"""First spawn key of the sensors' streams; the simulator's own streams use 0, 1, 2."""


@dataclass(frozen=True)
class GyroParams:
    """An ICM-20602-class gyroscope (body FRD), sampled at every call (the control rate).

    Noise: TDK DS-000176, 4 mdps/sqrt(Hz). Bias: a constant turn-on bias drawn once plus a
    first-order Gauss-Markov drift, both with Gazebo's ADIS16448 constants (``turn-on``
    0.5 deg/s, random walk 3.879e-5 rad/s^2/sqrt(Hz), tau 1000 s). ``bias_rad_s`` is a
    known constant bias added to them (for tests). Range: +-2000 deg/s.
    """

    noise_density_rad_s_rthz: float = 7.0e-5
    bias_rad_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_turn_on_rad_s: float = math.radians(0.5)
    bias_random_walk_rad_s2_rthz: float = 3.879e-5
    bias_tau_s: float = 1000.0
    range_rad_s: float = math.radians(2000.0)
    wrong_scale: float = 1.0
    wrong_offset_rad_s: tuple[float, float, float] = (0.1, 0.0, 0.0)


@dataclass(frozen=True)
class AccelParams:
    """An ICM-20602-class accelerometer (specific force, body FRD), sampled at every call.

    Noise: TDK DS-000176, 100 ug/sqrt(Hz). Bias: Gazebo's ADIS16448 turn-on (20 mg =
    0.196 m/s^2) and tau (300 s), plus the known constant ``bias_m_s2``; the drift's random
    walk is 3e-4 m/s^3/sqrt(Hz), the drift PX4's EKF2_ACC_B_NOISE default assumes at its
    100 Hz prediction (0.003 x sqrt(0.01 s)), a 0.37 mg stationary sigma. Gazebo's ADIS16448
    figure, 6e-3, is 20 times that: beyond what EKF2_ACC_B_NOISE can follow even at its
    maximum (0.01), it left 0.4 m/s of vertical velocity error (``docs/estimation.md``).
    Range: +-16 g.
    """

    noise_density_m_s2_rthz: float = 9.8e-4
    bias_m_s2: tuple[float, float, float] = (0.0, 0.0, 0.0)
    bias_turn_on_m_s2: float = 0.196
    bias_random_walk_m_s3_rthz: float = 3.0e-4
    bias_tau_s: float = 300.0
    range_m_s2: float = 16.0 * _G
    wrong_scale: float = 1.0
    wrong_offset_m_s2: tuple[float, float, float] = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class MagParams:
    """An HMC5883L-class magnetometer (body FRD, gauss) in the WMM field at home.

    Noise floor 2 mG (Honeywell data sheet); 50 Hz (the part does up to 75 Hz
    continuous; PX4's ``sensor_mag_sim`` runs at 50 Hz); range +-8.1 G. ``offset_frd_gauss``
    is a residual hard-iron offset (0: calibrated). ``wmm_decimal_year`` is the date
    of the field (fixed, so that runs do not depend on the clock).
    """

    noise_gauss: float = 0.002
    rate_hz: float = 50.0
    range_gauss: float = 8.1
    offset_frd_gauss: tuple[float, float, float] = (0.0, 0.0, 0.0)
    wmm_decimal_year: float = 2025.0
    wrong_scale: float = -1.0
    wrong_offset_gauss: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class BaroParams:
    """An MS5611-class barometer: ISA pressure at the true altitude, noise and drift.

    Noise 0.012 mbar RMS (the MS5611-01BA03 resolution at OSR 4096, about 10 cm); 50 Hz
    (8.22 ms per conversion, pressure and temperature alternating). Drift: a first-order
    Gauss-Markov process of 0.06 hPa (about 0.5 m) with a 1800 s time constant, starting
    at 0: an assumption standing for thermal and weather drift over a flight (the data
    sheet's +-1 mbar/yr long-term drift is irrelevant to a flight, and its +-1.5 mbar
    absolute accuracy is an offset the estimator absorbs). Range 10..1200 mbar.
    """

    noise_hPa: float = 0.012
    drift_hPa: float = 0.06
    drift_tau_s: float = 1800.0
    rate_hz: float = 50.0
    range_hPa: tuple[float, float] = (10.0, 1200.0)
    wrong_scale: float = 1.0
    wrong_offset_hPa: float = 10.0


@dataclass(frozen=True)
class GpsParams:
    """A u-blox M8-class receiver: NED position and velocity of the antenna (at the CG).

    Rate 5 Hz (PX4's default for u-blox; the M8 does up to 10 Hz with two systems).
    Latency 110 ms: each fix describes the vehicle ``latency_s`` before it is delivered
    (PX4's EKF2_GPS_DELAY default; Gazebo 120 ms, ArduPilot SITL 100 ms).

    Position error: a first-order Gauss-Markov process per axis whose stationary
    horizontal sigma is ``cep_m / 1.1774`` (2.5 m CEP, GPS+GLONASS, u-blox M8:
    sigma = 2.12 m), vertical ``vertical_factor`` times that (2, Gazebo's Z/XY ratio),
    time constant ``position_tau_s`` (an assumption: the slowly varying ionosphere,
    ephemeris and clock errors of a standalone fix). It starts at 0: the simulator's
    NED origin is where the receiver put home (as PX4 sets its origin from the first
    fix). Velocity: white noise, 0.05 m/s horizontal (M8 data sheet), twice that down.

    Reported: fix type 3 and eph/epv = the horizontal/vertical position sigma while
    ``satellites_used`` (PX4's SIM_GPS_USED, default 10) is at least 4; below 4 no fix
    and accuracies of 100 m (PX4 ``sensor_gps_sim``). Speed accuracy: the RMS of the
    velocity noise.
    """

    rate_hz: float = 5.0
    latency_s: float = 0.110
    cep_m: float = 2.5
    vertical_factor: float = 2.0
    position_tau_s: float = 3600.0
    velocity_noise_m_s: float = 0.05
    velocity_noise_down_m_s: float = 0.1
    satellites_used: int = 10
    garbage_radius_m: float = 1000.0
    garbage_speed_m_s: float = 50.0
    wrong_scale: float = 1.0
    wrong_offset_ned_m: tuple[float, float, float] = (50.0, 0.0, 0.0)

    @property
    def sigma_horizontal_m(self) -> float:
        """The stationary per-axis horizontal sigma: CEP = 1.1774 sigma for a circular Gaussian."""
        return self.cep_m / math.sqrt(2.0 * math.log(2.0))

    @property
    def sigma_vertical_m(self) -> float:
        return self.vertical_factor * self.sigma_horizontal_m


@dataclass(frozen=True)
class FailureEffects:
    """How the failure types that need a magnitude act (shared by every sensor)."""

    slow_factor: int = 5                # SLOW: one sample in this many
    delayed_s: float = 0.5              # DELAYED: extra latency
    drop_probability: float = 0.5       # INTERMITTENT: chance that a sample is lost

    def __post_init__(self):
        if isinstance(self.slow_factor, bool) or not isinstance(self.slow_factor, int) \
                or self.slow_factor < 1:
            raise ValueError(f"slow_factor must be an integer >= 1, got {self.slow_factor!r}")
        if not (math.isfinite(self.delayed_s) and self.delayed_s >= 0.0):
            raise ValueError(f"delayed_s must be >= 0, got {self.delayed_s!r}")
        if not 0.0 <= self.drop_probability <= 1.0:
            raise ValueError(f"drop_probability must be in [0, 1], got {self.drop_probability!r}")


@dataclass(frozen=True)
class SensorParams:
    """The simulator's sensor parameters, one frozen dataclass per sensor."""

    gyro: GyroParams = field(default_factory=GyroParams)
    accel: AccelParams = field(default_factory=AccelParams)
    mag: MagParams = field(default_factory=MagParams)
    baro: BaroParams = field(default_factory=BaroParams)
    gps: GpsParams = field(default_factory=GpsParams)
    failure: FailureEffects = field(default_factory=FailureEffects)

    @classmethod
    def ideal(cls) -> "SensorParams":
        """Exact sensors: no noise, bias, drift, offset or latency (rates unchanged)."""
        return cls(
            gyro=GyroParams(noise_density_rad_s_rthz=0.0, bias_turn_on_rad_s=0.0,
                            bias_random_walk_rad_s2_rthz=0.0),
            accel=AccelParams(noise_density_m_s2_rthz=0.0, bias_turn_on_m_s2=0.0,
                              bias_random_walk_m_s3_rthz=0.0),
            mag=MagParams(noise_gauss=0.0),
            baro=BaroParams(noise_hPa=0.0, drift_hPa=0.0),
            gps=GpsParams(latency_s=0.0, cep_m=0.0, velocity_noise_m_s=0.0,
                          velocity_noise_down_m_s=0.0))


class BaroReading(NamedTuple):
    time_s: float
    pressure_hPa: float
    temperature_degC: float
    pressure_alt_m: float           # ISA altitude of the pressure, m AMSL


class GpsReading(NamedTuple):
    time_s: float                   # when it is delivered
    sample_time_s: float            # the instant it describes (time_s - latency)
    position_ned_m: tuple[float, float, float]
    velocity_ned_m_s: tuple[float, float, float]
    fix_type: int                   # GPS_FIX_TYPE: 3 (3D) or 0 (no fix)
    satellites_used: int
    eph_m: float
    epv_m: float
    speed_accuracy_m_s: float


class SensorReadings(NamedTuple):
    """What the sensors deliver at one instant; ``None``: no new sample."""

    time_s: float
    gyro_frd_rad_s: tuple[float, float, float] | None
    accel_frd_m_s2: tuple[float, float, float] | None
    mag_frd_gauss: tuple[float, float, float] | None
    baro: BaroReading | None
    gps: GpsReading | None


class _Sensor:
    """Sampling slots, failures and latency, common to every sensor.

    A subclass computes a fresh sample (a tuple of floats) at each slot of its rate and
    hands it to :meth:`_emit`, which applies ``failure`` and the latency and returns the
    ``(sample_time_us, values)`` delivered now, or None.
    """

    unit: int       # MAVLink FAILURE_UNIT

    def __init__(self, rate_hz: float | None, latency_s: float, garbage_lo, garbage_hi,
                 wrong_scale: float, wrong_offset, effects: FailureEffects,
                 failure_rng: np.random.Generator):
        self._failure = FAILURE_OK
        self._period_us = None if rate_hz is None else _period_us(rate_hz)
        self._latency_us = round(latency_s * 1e6)
        self._garbage_lo, self._garbage_hi = np.asarray(garbage_lo), np.asarray(garbage_hi)
        self._wrong_scale, self._wrong_offset = wrong_scale, tuple(wrong_offset)
        self._effects, self._failure_rng = effects, failure_rng
        self._slot = None
        self._slow_count = 0
        self._held = None           # the last good sample, for STUCK
        self._pending = []          # (release_us, sample_us, values)
        self._release_us = 0        # the earliest release time in _pending (when not empty)

    @property
    def failure(self) -> int:
        """The FAILURE_TYPE in force (FAILURE_OK: working)."""
        return self._failure

    @failure.setter
    def failure(self, failure_type: int) -> None:
        if isinstance(failure_type, bool) or failure_type not in _FAILURE_TYPES:
            raise ValueError(f"failure must be a FAILURE_TYPE {FAILURE_OK}..{FAILURE_INTERMITTENT}, "
                             f"got {failure_type!r}")
        self._failure = int(failure_type)

    def restart(self) -> None:
        """The error states back to their start (a reset of the world): nothing pending,
        nothing held; the subclasses' drifting errors to zero. The turn-on biases and the
        random streams go on."""
        self._pending, self._release_us, self._held = [], 0, None

    def _due(self, t_us: int) -> bool:
        """True at the first call in each sampling slot (always, without a rate)."""
        if self._period_us is None:
            return True
        slot = t_us // self._period_us
        if slot == self._slot:
            return False
        self._slot = slot
        return True

    def _idle(self, t_us: int) -> bool:
        """True if this call's slot was sampled already and :meth:`_emit` would return None
        without changing anything (nothing pending, or nothing released yet and not OFF):
        the sensors skip such a call (about half of the steps for a 50 Hz sensor at 100 Hz)."""
        if t_us // self._period_us != self._slot:
            return False
        return not self._pending or (self._failure != FAILURE_OFF and t_us < self._release_us)

    def _emit(self, t_us: int, values: tuple | None):
        """Apply the failure to a fresh sample (None: no new sample) and the latency."""
        failure = self._failure
        if failure == FAILURE_OK and not self._latency_us and not self._pending:
            if values is None:
                return None
            self._held = values
            return t_us, values
        if failure == FAILURE_OFF:
            self._pending.clear()
            return None
        if values is not None:
            values = self._fail(values, failure)
        if values is not None:
            delay_us = self._latency_us
            if failure == FAILURE_DELAYED:
                delay_us += round(self._effects.delayed_s * 1e6)
            if delay_us == 0 and not self._pending:
                return t_us, values
            release_us = t_us + delay_us
            if not self._pending or release_us < self._release_us:
                self._release_us = release_us
            self._pending.append((release_us, t_us, values))
        return self._release(t_us)

    def _fail(self, values: tuple, failure: int) -> tuple | None:
        if failure == FAILURE_STUCK:
            return self._held if self._held is not None else values
        self._held = values
        if failure == FAILURE_GARBAGE:
            return tuple(self._failure_rng.uniform(self._garbage_lo, self._garbage_hi).tolist())
        if failure == FAILURE_WRONG:
            s = self._wrong_scale
            return tuple(s * v + o for v, o in zip(values, self._wrong_offset))
        if failure == FAILURE_SLOW:
            self._slow_count += 1
            return values if (self._slow_count - 1) % self._effects.slow_factor == 0 else None
        if failure == FAILURE_INTERMITTENT:
            return None if self._failure_rng.random() < self._effects.drop_probability else values
        return values

    def _release(self, t_us: int):
        """The newest pending sample whose release time has come (older due ones are lost)."""
        if not self._pending or t_us < self._release_us:
            return None
        due = [p for p in self._pending if p[0] <= t_us]
        self._pending = [p for p in self._pending if p[0] > t_us]
        if self._pending:
            self._release_us = min(p[0] for p in self._pending)
        _, sample_us, values = max(due, key=lambda p: p[1])
        return sample_us, values


def _period_us(rate_hz: float) -> int:
    if not (math.isfinite(rate_hz) and rate_hz > 0.0):
        raise ValueError(f"sensor rate must be positive, got {rate_hz!r} Hz")
    return max(round(1e6 / rate_hz), 1)


class _Inertial(_Sensor):
    """A 3-axis inertial sensor: truth + turn-on bias + Gauss-Markov bias + white noise,
    saturated to its range (Gazebo's IMU model, ``gazebo_imu_plugin.cpp``)."""

    fields: tuple[str, ...]     # the parameter names of: density, constant bias, turn-on
                                # sigma, random walk, tau, range, wrong scale, wrong offset

    def __init__(self, p, period_s: float, rngs, effects: FailureEffects):
        density, bias, turn_on, random_walk, tau_s, range_, wrong_scale, wrong_offset = (
            getattr(p, name) for name in self.fields)
        noise_rng, failure_rng = rngs
        super().__init__(None, 0.0, (-range_,) * 3, (range_,) * 3, wrong_scale, wrong_offset,
                         effects, failure_rng)
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ValueError(f"IMU sample period must be positive, got {period_s!r} s")
        self._turn_on = (np.asarray(bias, dtype=float)
                         + turn_on * noise_rng.standard_normal(3)).tolist()
        self._bias = [0.0, 0.0, 0.0]
        self._phi = math.exp(-period_s / tau_s)
        self._sigma_bias = random_walk * math.sqrt(tau_s / 2.0 * (1.0 - self._phi ** 2))
        self._sigma = density / math.sqrt(period_s)      # per-sample sigma = density / sqrt(dt)
        self._range = range_
        self._noise = NormalList(noise_rng)

    def restart(self) -> None:
        super().restart()
        self._bias = [0.0, 0.0, 0.0]

    @property
    def bias(self) -> tuple[float, float, float]:
        """The bias in force now (turn-on + drift), in the output's units."""
        return tuple(a + b for a, b in zip(self._turn_on, self._bias))

    index: int      # the first of the three signals of ``y`` this sensor measures

    def sample(self, t_us: int, y) -> tuple[float, float, float] | None:
        """A sample of the signals ``y[index:index + 3]`` (noise, bias drift and range), every call."""
        ns = self._noise
        i = ns.next
        if i + 6 > len(ns.buffer):
            i = ns.refill(6)
        ns.next = i + 6
        n = ns.buffer
        phi, sb, s = self._phi, self._sigma_bias, self._sigma
        b, b0 = self._bias, self._turn_on
        b[0], b[1], b[2] = (phi * b[0] + sb * n[i + 3], phi * b[1] + sb * n[i + 4],
                            phi * b[2] + sb * n[i + 5])
        j = self.index
        out = (y[j] + b0[0] + b[0] + s * n[i], y[j + 1] + b0[1] + b[1] + s * n[i + 1],
               y[j + 2] + b0[2] + b[2] + s * n[i + 2])
        r = self._range
        if max(out) > r or min(out) < -r:
            out = tuple(min(max(c, -r), r) for c in out)
        if self._failure == FAILURE_OK and not self._pending and not self._latency_us:
            self._held = out            # _emit's fast path, inline
            return out
        delivered = self._emit(t_us, out)
        return None if delivered is None else delivered[1]


class Gyro(_Inertial):
    unit = mavlink.FAILURE_UNIT_SENSOR_GYRO
    index = YW
    fields = ("noise_density_rad_s_rthz", "bias_rad_s", "bias_turn_on_rad_s",
              "bias_random_walk_rad_s2_rthz", "bias_tau_s", "range_rad_s", "wrong_scale",
              "wrong_offset_rad_s")


class Accel(_Inertial):
    unit = mavlink.FAILURE_UNIT_SENSOR_ACCEL
    index = YF
    fields = ("noise_density_m_s2_rthz", "bias_m_s2", "bias_turn_on_m_s2",
              "bias_random_walk_m_s3_rthz", "bias_tau_s", "range_m_s2", "wrong_scale",
              "wrong_offset_m_s2")


class Magnetometer(_Sensor):
    """The earth field rotated into body FRD, plus the hard-iron offset and white noise."""

    unit = mavlink.FAILURE_UNIT_SENSOR_MAG

    def __init__(self, p: MagParams, field_ned_gauss, rngs, effects: FailureEffects):
        noise_rng, failure_rng = rngs
        r = p.range_gauss
        super().__init__(p.rate_hz, 0.0, (-r,) * 3, (r,) * 3, p.wrong_scale,
                         p.wrong_offset_gauss, effects, failure_rng)
        self.field_ned_gauss = tuple(float(c) for c in field_ned_gauss)
        self._p = p
        self._noise = NormalList(noise_rng)

    def sample(self, t_us: int, y) -> tuple[float, float, float] | None:
        """The field at the attitude ``y[YQ:YQ + 4]`` (the signal vector), at the rate."""
        if self._idle(t_us):
            return None
        values = None
        if self._due(t_us):
            fn, fe, fd = self.field_ned_gauss
            m0, m1, m2 = ned_to_body(y[YQ], y[YQ + 1], y[YQ + 2], y[YQ + 3], fn, fe, fd)
            n = self._noise.take(3)
            s, o, r = self._p.noise_gauss, self._p.offset_frd_gauss, self._p.range_gauss
            values = (min(max(m0 + o[0] + s * n[0], -r), r), min(max(m1 + o[1] + s * n[1], -r), r),
                      min(max(m2 + o[2] + s * n[2], -r), r))
        delivered = self._emit(t_us, values)
        return None if delivered is None else delivered[1]


class Barometer(_Sensor):
    """ISA pressure at the true altitude AMSL, plus a Gauss-Markov drift and white noise."""

    unit = mavlink.FAILURE_UNIT_SENSOR_BARO

    def __init__(self, p: BaroParams, rngs, effects: FailureEffects):
        noise_rng, failure_rng = rngs
        lo, hi = p.range_hPa
        t_lo, t_hi = BARO_TEMPERATURE_RANGE_DEGC
        super().__init__(p.rate_hz, 0.0, (lo, t_lo), (hi, t_hi), p.wrong_scale,
                         (p.wrong_offset_hPa, 0.0), effects, failure_rng)
        self._p = p
        self._phi = math.exp(-1.0 / (p.rate_hz * p.drift_tau_s))
        self._sigma_drift = p.drift_hPa * math.sqrt(1.0 - self._phi ** 2)
        self.drift_hPa = 0.0
        self._noise = NormalList(noise_rng)

    def restart(self) -> None:
        super().restart()
        self.drift_hPa = 0.0

    def sample(self, t_us: int, y, home_alt_m: float) -> BaroReading | None:
        """The pressure at the altitude AMSL ``home_alt_m - y[YP + 2]`` (the signal vector's
        down position below the home altitude), at the rate."""
        if self._idle(t_us):
            return None
        values = None
        if self._due(t_us):
            alt_amsl_m = home_alt_m - y[YP + 2]
            n0, n1 = self._noise.take(2)
            self.drift_hPa = self._phi * self.drift_hPa + self._sigma_drift * n1
            pressure_hPa, temperature_degC = isa_baro(alt_amsl_m)
            lo, hi = self._p.range_hPa
            pressure_hPa = min(max(pressure_hPa + self.drift_hPa + self._p.noise_hPa * n0, lo), hi)
            values = (pressure_hPa, temperature_degC)
        delivered = self._emit(t_us, values)
        if delivered is None:
            return None
        pressure_hPa, temperature_degC = delivered[1]
        return BaroReading(t_us * 1e-6, pressure_hPa, temperature_degC, isa_altitude_m(pressure_hPa))


class Gps(_Sensor):
    """Truth + Gauss-Markov position error + white velocity noise, delivered after the latency."""

    unit = mavlink.FAILURE_UNIT_SENSOR_GPS

    def __init__(self, p: GpsParams, rngs, effects: FailureEffects):
        noise_rng, failure_rng = rngs
        r, v = p.garbage_radius_m, p.garbage_speed_m_s
        super().__init__(p.rate_hz, p.latency_s, (-r, -r, -r, -v, -v, -v), (r, r, r, v, v, v),
                         p.wrong_scale, (*p.wrong_offset_ned_m, 0.0, 0.0, 0.0), effects, failure_rng)
        self._p = p
        self.satellites_used = p.satellites_used
        self._phi = math.exp(-1.0 / (p.rate_hz * p.position_tau_s))
        b = math.sqrt(1.0 - self._phi ** 2)
        self._sigma_error = (b * p.sigma_horizontal_m, b * p.sigma_horizontal_m,
                             b * p.sigma_vertical_m)
        self._sigma_velocity = (p.velocity_noise_m_s, p.velocity_noise_m_s, p.velocity_noise_down_m_s)
        self.position_error_ned_m = (0.0, 0.0, 0.0)
        self._noise = NormalList(noise_rng)

    def restart(self) -> None:
        super().restart()
        self.position_error_ned_m = (0.0, 0.0, 0.0)

    def sample(self, t_us: int, y) -> GpsReading | None:
        """A fix of the position and velocity ``y[YP:YP + 3]``, ``y[YV:YV + 3]`` (the signal
        vector), at the rate, delivered after the latency."""
        if self._idle(t_us):
            return None
        values = None
        if self._due(t_us):
            n = self._noise.take(6)
            phi, se, sv = self._phi, self._sigma_error, self._sigma_velocity
            e0, e1, e2 = self.position_error_ned_m
            e = (phi * e0 + se[0] * n[0], phi * e1 + se[1] * n[1], phi * e2 + se[2] * n[2])
            self.position_error_ned_m = e
            values = (y[YP] + e[0], y[YP + 1] + e[1], y[YP + 2] + e[2],
                      y[YV] + sv[0] * n[3], y[YV + 1] + sv[1] * n[4], y[YV + 2] + sv[2] * n[5])
        delivered = self._emit(t_us, values)
        if delivered is None:
            return None
        sample_us, v = delivered
        p = self._p
        if self.satellites_used >= GPS_MIN_SATELLITES:
            fix, eph, epv = GPS_FIX_3D, p.sigma_horizontal_m, p.sigma_vertical_m
            sacc = math.hypot(math.sqrt(2.0) * p.velocity_noise_m_s, p.velocity_noise_down_m_s)
        else:
            fix, eph = GPS_FIX_NONE, GPS_NO_FIX_ACCURACY_M
            epv = sacc = GPS_NO_FIX_ACCURACY_M
        return GpsReading(t_us * 1e-6, sample_us * 1e-6, v[:3], v[3:], fix, self.satellites_used,
                          eph, epv, sacc)


class Sensors:
    """The vehicle's sensors, sampled once per control step from the simulator's truth.

    Parameters
    ----------
    params : SensorParams
        Every sensor's constants (:meth:`SensorParams.ideal` for exact sensors).
    seed : int
        The simulator's seed; each sensor draws from its own streams spawned from it.
    home : (lat_deg, lon_deg, alt_m)
        Geodetic position of the NED origin: the earth field and the baro's altitude AMSL.
    imu_period_s : float
        The IMU's sample period (the control period): the per-sample noise sigma is
        density / sqrt(period).

    Attributes ``gyro``, ``accel``, ``mag``, ``baro``, ``gps`` are the models; each has a
    ``failure`` (a FAILURE_TYPE number) and ``unit`` (its FAILURE_UNIT); ``by_unit``
    maps FAILURE_UNIT numbers to them.
    """

    def __init__(self, params: SensorParams = SensorParams(), seed: int = 0,
                 home=PX4_SITL_HOME, imu_period_s: float = 0.01):
        self.params = params
        self.home = tuple(float(c) for c in home)
        self._seed, self._imu_period_s = seed, imu_period_s
        self._field_ned = earth_field_ned_gauss(*self.home, params.mag.wmm_decimal_year)
        self._build()

    def _build(self) -> None:
        """Every sensor model as at start: its random streams spawned from the seed afresh."""
        keys = iter(range(_SENSOR_SPAWN_KEY, _SENSOR_SPAWN_KEY + 10))

        def rngs():
            return tuple(np.random.default_rng(np.random.SeedSequence(self._seed, spawn_key=(next(keys),)))
                         for _ in range(2))
        params, e = self.params, self.params.failure
        self.gyro = Gyro(params.gyro, self._imu_period_s, rngs(), e)
        self.accel = Accel(params.accel, self._imu_period_s, rngs(), e)
        self.mag = Magnetometer(params.mag, self._field_ned, rngs(), e)
        self.baro = Barometer(params.baro, rngs(), e)
        self.gps = Gps(params.gps, rngs(), e)
        self.by_unit = {s.unit: s for s in (self.gyro, self.accel, self.mag, self.baro, self.gps)}

    def restart(self) -> None:
        """A reset of the world: every sensor as at start, its random streams too, so that a
        reset vehicle reads what a freshly started one with the same seed reads (the same
        turn-on biases, noise, GPS position error and drifts, counted from the reset; nothing
        in flight in the latencies; every failure cleared). The satellites in use
        (SIM_GPS_USED) stay, as every SIM_* parameter does."""
        satellites = self.gps.satellites_used
        self._build()
        self.gps.satellites_used = satellites

    @property
    def declination_deg(self) -> float:
        """The declination of the earth field the magnetometer measures."""
        n, e, _ = self.mag.field_ned_gauss
        return math.degrees(math.atan2(e, n))

    def sample(self, time_s: float, y) -> SensorReadings:
        """What every sensor delivers at ``time_s`` for the exact signal vector ``y``
        (``Simulator.true_signals()[0]``, laid out as :mod:`sim.measurement` says)."""
        t_us = round(time_s * 1e6)
        return SensorReadings(time_s, self.gyro.sample(t_us, y), self.accel.sample(t_us, y),
                              self.mag.sample(t_us, y), self.baro.sample(t_us, y, self.home[2]),
                              self.gps.sample(t_us, y))

