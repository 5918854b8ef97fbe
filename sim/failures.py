"""The failures of the simulated world: motors, sensors and the battery.

One place for what each FAILURE_TYPE does (docs/hil-link.md, *Failures*; the
combinations modelled are :data:`mavkit.failures.SIMULATED`):

- :class:`FailureChannel`: one sensor reading (a tuple of floats) under a FAILURE_TYPE,
  whatever produced it (today the simulator's measurement, later the sensor models of
  ``sim/sensors.py``, which call :meth:`FailureChannel.apply` on their samples).
- :class:`SensorFailures`: the channels of the gyro, accelerometer, magnetometer,
  barometer and GPS, and of the state message's fields that those sensors observe
  (ODOMETRY: position and velocity by GPS, then baro for the vertical; attitude and
  rates by the gyro). :class:`sim.hil_messages.HilEncoder` applies them.
- :class:`Failures`: MAV_CMD_INJECT_FAILURE semantics for the whole world (motor gains
  into the plant, sensors, battery), and the ``--fail`` schedule.

Every random choice (GARBAGE values, INTERMITTENT drops) comes from a generator seeded
from the simulator's seed, one per channel, so a run with the same commands at the
same steps repeats exactly.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass

import numpy as np

from airframes import G_M_S2
from mavkit.failures import (ACCEL, BARO, BATTERY, GARBAGE, GPS, GYRO, INSTANCES,
                             INTERMITTENT, MAG, MOTOR, OFF, OK, SENSORS, SLOW, STUCK, TYPE_NAMES,
                             WRONG, FailureSpec, simulated)
from mavkit.geo import PX4_SITL_HOME
from mavkit.sim_params import BY_NAME

from .atmosphere import isa_altitude_m, isa_baro

__all__ = ["FailureEffects", "FailureChannel", "SensorFailures", "Failures", "GPS_MIN_SATELLITES"]

GPS_MIN_SATELLITES = 4
"""Fewer satellites used (SIM_GPS_USED) than this: no fix (PX4 ``sensor_gps_sim``)."""

_SPAWN_KEY = 32
"""First spawn key of the channels' generators (the simulator's streams use 0..2, the
sensor models 16..25)."""


@dataclass(frozen=True)
class FailureEffects:
    """The magnitudes of the failures (the sensor models' defaults where they have one)."""

    motor_wrong_gain: float = 0.5                       # MOTOR WRONG: this fraction of the thrust
    gps_wrong_offset_ned_m: tuple[float, float, float] = (50.0, 0.0, 0.0)
    gps_garbage_radius_m: float = 1000.0                # GARBAGE: uniform in +-radius per axis
    gps_garbage_speed_m_s: float = 50.0
    gyro_wrong_offset_rad_s: tuple[float, float, float] = (0.1, 0.0, 0.0)
    gyro_range_rad_s: float = math.radians(2000.0)
    accel_wrong_offset_m_s2: tuple[float, float, float] = (1.0, 0.0, 0.0)
    accel_range_m_s2: float = 16.0 * G_M_S2
    mag_wrong_scale: float = -1.0                       # the field reversed
    mag_range_gauss: float = 8.1
    baro_wrong_offset_hPa: float = 10.0                 # about 83 m low at sea level
    baro_range_hPa: tuple[float, float] = (10.0, 1200.0)
    baro_temperature_range_degC: tuple[float, float] = (-40.0, 85.0)
    slow_factor: int = 5                                # SLOW: one sample in this many
    delayed_s: float = 0.5                              # DELAYED: this much older
    drop_probability: float = 0.5                       # INTERMITTENT: chance a sample is lost


class FailureChannel:
    """One reading (a tuple of floats) under a FAILURE_TYPE.

    :meth:`apply` takes each fresh sample and returns what is delivered instead, or None
    for no sample: OK the sample; OFF None; STUCK the first sample after the failure
    began, repeated; GARBAGE uniform in ``[lo, hi]`` per element; WRONG
    ``wrong_scale * value + wrong_offset``; SLOW one sample in ``slow_factor``; DELAYED
    the sample of ``delayed_s`` earlier (None until there is one); INTERMITTENT each
    sample lost with ``drop_probability``. Setting :attr:`failure` to a new type starts it
    afresh (a repeated command changes nothing).
    """

    def __init__(self, lo, hi, wrong_offset, wrong_scale: float = 1.0,
                 effects: FailureEffects = FailureEffects(), rng: np.random.Generator | None = None):
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.wrong_offset, self.wrong_scale = tuple(wrong_offset), wrong_scale
        self.effects = effects
        self._rng = rng if rng is not None else np.random.default_rng(0)
        self._delay_us = round(effects.delayed_s * 1e6)
        self._failure = OK
        self._restart()

    def _restart(self) -> None:
        self._held = None
        self._count = 0
        self._pending: deque = deque()

    @property
    def failure(self) -> int:
        """The FAILURE_TYPE in force (OK: working)."""
        return self._failure

    @failure.setter
    def failure(self, failure_type: int) -> None:
        if failure_type not in TYPE_NAMES:
            raise ValueError(f"failure must be a FAILURE_TYPE, got {failure_type!r}")
        if failure_type != self._failure:
            self._failure = failure_type
            self._restart()

    def configure(self, failure_type: int, wrong_offset) -> None:
        """Set the failure and the WRONG offset together (restarts if either changes)."""
        wrong_offset = tuple(wrong_offset)
        if wrong_offset != self.wrong_offset:
            self.wrong_offset = wrong_offset
            self._failure = OK
        self.failure = failure_type

    def apply(self, t_us: int, values: tuple) -> tuple | None:
        """What is delivered at ``t_us`` for the fresh sample ``values``."""
        failure = self._failure
        if failure == OK:
            return values
        if failure == OFF:
            return None
        if failure == STUCK:
            if self._held is None:
                self._held = values
            return self._held
        if failure == GARBAGE:
            return tuple(self._rng.uniform(self.lo, self.hi).tolist())
        if failure == WRONG:
            s = self.wrong_scale
            return tuple(s * v + o for v, o in zip(values, self.wrong_offset))
        if failure == SLOW:
            self._count += 1
            return values if (self._count - 1) % self.effects.slow_factor == 0 else None
        if failure == INTERMITTENT:
            return None if self._rng.random() < self.effects.drop_probability else values
        # DELAYED: the newest sample at least delayed_s old; older due ones are superseded
        pending = self._pending
        pending.append((t_us, values))
        due = None
        while pending and pending[0][0] <= t_us - self._delay_us:
            due = pending.popleft()[1]
        return due


_NAN2, _NAN4, _NAN7 = (math.nan,) * 2, (math.nan,) * 4, (math.nan,) * 7


class SensorFailures:
    """The sensors' failure channels and what they leave of the state message.

    Sensor channels (what HIL_SENSOR and HIL_GPS carry): ``gyro`` (body rates, rad/s),
    ``accel`` (specific force, m/s^2), ``mag`` (gauss), ``baro`` ((pressure hPa,
    temperature degC)), ``gps`` ((north, east, down m, vn, ve, vd m/s), at the fix rate).
    ``by_unit`` maps FAILURE_UNIT numbers to them. ``gps_satellites`` is SIM_GPS_USED.

    State channels (the ODOMETRY fields those sensors observe, per step, see
    :meth:`state`): ``horizontal`` (north, east, vn, ve) follows the GPS (OFF without a
    fix); ``vertical`` (down, vd) is exact while the GPS or the baro works, else follows
    the GPS if it still delivers, else the baro; ``attitude`` (quaternion, body rates)
    follows the gyro. No sample: NaN.

    ``active`` is False while everything works (the encoder then takes its fast path).
    """

    def __init__(self, effects: FailureEffects = FailureEffects(), seed: int = 0,
                 home_alt_m: float = PX4_SITL_HOME[2]):
        self.effects = e = effects
        keys = iter(range(_SPAWN_KEY, _SPAWN_KEY + 8))

        def channel(lo, hi, offset, scale=1.0):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(next(keys),)))
            return FailureChannel(lo, hi, offset, scale, e, rng)

        r, a, m = e.gyro_range_rad_s, e.accel_range_m_s2, e.mag_range_gauss
        R, V = e.gps_garbage_radius_m, e.gps_garbage_speed_m_s
        on, oe, od = e.gps_wrong_offset_ned_m
        (p_lo, p_hi), (t_lo, t_hi) = e.baro_range_hPa, e.baro_temperature_range_degC
        self.gyro = channel((-r,) * 3, (r,) * 3, e.gyro_wrong_offset_rad_s)
        self.accel = channel((-a,) * 3, (a,) * 3, e.accel_wrong_offset_m_s2)
        self.mag = channel((-m,) * 3, (m,) * 3, (0.0,) * 3, e.mag_wrong_scale)
        self.baro = channel((p_lo, t_lo), (p_hi, t_hi), (e.baro_wrong_offset_hPa, 0.0))
        self.gps = channel((-R, -R, -R, -V, -V, -V), (R, R, R, V, V, V), (on, oe, od, 0.0, 0.0, 0.0))
        self.horizontal = channel((-R, -R, -V, -V), (R, R, V, V), (on, oe, 0.0, 0.0))
        self.vertical = channel((-R, -V), (R, V), (0.0, 0.0))
        self.attitude = channel((-1.0,) * 4 + (-r,) * 3, (1.0,) * 4 + (r,) * 3,
                                (0.0,) * 4 + tuple(e.gyro_wrong_offset_rad_s))
        self.by_unit = {GYRO: self.gyro, ACCEL: self.accel, MAG: self.mag, BARO: self.baro,
                        GPS: self.gps}
        p_home = isa_baro(home_alt_m)[0]
        self._baro_wrong_down_m = home_alt_m - isa_altitude_m(p_home + e.baro_wrong_offset_hPa)
        self.gps_satellites = BY_NAME["SIM_GPS_USED"].default
        self.active = False

    @property
    def gps_fix(self) -> bool:
        return self.gps_satellites >= GPS_MIN_SATELLITES

    def set(self, unit: int, failure_type: int) -> None:
        """Fail (or restore, with OK) the sensor of FAILURE_UNIT ``unit``."""
        self.by_unit[unit].failure = failure_type
        self._derive()

    def set_satellites(self, satellites: int) -> None:
        """SIM_GPS_USED: below :data:`GPS_MIN_SATELLITES` the GPS has no fix."""
        self.gps_satellites = int(satellites)
        self._derive()

    def _derive(self) -> None:
        """The state channels' failures from the sensors'."""
        gps = self.gps.failure if self.gps_fix else OFF
        baro = self.baro.failure
        self.horizontal.failure = gps
        if gps == OK or baro == OK:
            self.vertical.configure(OK, self.vertical.wrong_offset)
        elif gps != OFF:
            self.vertical.configure(gps, (self.effects.gps_wrong_offset_ned_m[2], 0.0))
        else:
            self.vertical.configure(baro, (self._baro_wrong_down_m, 0.0))
        self.attitude.failure = self.gyro.failure
        self.active = not self.gps_fix or any(c.failure != OK for c in self.by_unit.values())

    def state(self, t_us: int, position_ned_m, quaternion_wxyz, velocity_ned_m_s, rate_frd_rad_s):
        """ODOMETRY's ``(x, y, z, q (4), vx, vy, vz, rollspeed, pitchspeed, yawspeed)`` that the
        working sensors observe at ``t_us``; NaN where none does."""
        n, e, d = position_ned_m
        vn, ve, vd = velocity_ned_m_s
        h = self.horizontal.apply(t_us, (n, e, vn, ve)) or _NAN4
        v = self.vertical.apply(t_us, (d, vd)) or _NAN2
        a = self.attitude.apply(t_us, (*quaternion_wxyz, *rate_frd_rad_s)) or _NAN7
        if self.attitude.failure == GARBAGE:                # any attitude, but a rotation
            norm = math.sqrt(sum(c * c for c in a[:4])) or 1.0
            a = (*(c / norm for c in a[:4]), *a[4:])
        return (h[0], h[1], v[0], *a[:4], h[2], h[3], v[1], *a[4:])


class Failures:
    """Every failure of the world: MAV_CMD_INJECT_FAILURE semantics and the ``--fail`` schedule.

    Parameters
    ----------
    sim : sim.Simulator
        The plant: a MOTOR failure sets its :attr:`~sim.Simulator.motor_gain` (OFF 0, WRONG
        ``motor_wrong_gain``, OK 1; instance 0 = every rotor, else rotor 1 front, 2 right,
        3 back, 4 left).
    sensors : SensorFailures
    battery : sim.battery.Battery
        Its ``failure`` is set by BATTERY failures.
    schedule : iterable of mavkit.failures.FailureSpec
        Failures to inject at simulation times (:meth:`due`), in time order, command-line
        order for equal times.
    log : callable or None
        Receives one line per failure injected.
    """

    def __init__(self, sim, sensors: SensorFailures, battery, schedule=(), log=None):
        self.sim, self.sensors, self.battery, self.log = sim, sensors, battery, log
        self.motor_gain = list(sim.motor_gain)
        self._schedule = deque(sorted(schedule, key=lambda s: s.time_s))
        self.next_due_us = self._next_due_us()

    def _next_due_us(self) -> int | None:
        return round(self._schedule[0].time_s * 1e6) if self._schedule else None

    def due(self, time_usec: int) -> None:
        """Inject the scheduled failures whose time has come at step ``time_usec``."""
        while self._schedule and round(self._schedule[0].time_s * 1e6) <= time_usec:
            spec = self._schedule.popleft()
            self.inject(spec.unit, spec.failure_type, spec.instance, time_usec)
        self.next_due_us = self._next_due_us()

    def inject(self, unit: int, failure_type: int, instance: int, time_usec: int) -> bool:
        """Apply MAV_CMD_INJECT_FAILURE's (unit, type, instance); False (UNSUPPORTED) for a
        combination the simulator does not model, changing nothing."""
        if not simulated(unit, failure_type, instance):
            return False
        if unit == MOTOR:
            gain = {OK: 1.0, OFF: 0.0, WRONG: self.sensors.effects.motor_wrong_gain}[failure_type]
            for i in range(INSTANCES[MOTOR]) if instance == 0 else (instance - 1,):
                self.motor_gain[i] = gain
            self.sim.motor_gain = self.motor_gain
        elif unit == BATTERY:
            self.battery.failure = failure_type
        elif unit in SENSORS:
            self.sensors.set(unit, failure_type)
        if self.log is not None:
            self.log(f"failure {FailureSpec(unit, instance, failure_type, time_usec * 1e-6)}")
        return True
