"""The failures of the simulated world: motors, sensors and the battery.

One place for what each FAILURE_TYPE does (docs/hil-link.md, *Failures*; the
combinations modelled are :data:`mavkit.failures.SIMULATED`):

- :class:`FailureChannel`: one sensor reading (a tuple of floats) under a FAILURE_TYPE,
  whatever produced it (today the simulator's measurement; the sensor models of
  ``sim/sensors.py`` have the same semantics in ``_Sensor._emit``, latency included).
- :class:`SensorFailures`: the channels of the gyro, accelerometer, magnetometer,
  barometer and GPS, and of the state message's fields that those sensors observe
  (ODOMETRY: position and velocity by GPS, then baro for the vertical; attitude and
  rates by the gyro), with the sensor models' magnitudes (:class:`sim.sensors.SensorParams`:
  each sensor's range for GARBAGE, its ``wrong_scale``/``wrong_offset``, and
  :class:`sim.sensors.FailureEffects`). :class:`sim.hil_messages.HilEncoder` applies them.
- :class:`Failures`: MAV_CMD_INJECT_FAILURE semantics for the whole world (motor gains
  into the plant, sensors, battery), and the ``--fail`` schedule.

Every random choice (GARBAGE values, INTERMITTENT drops) comes from a generator seeded
from the simulator's seed, one per channel, so a run with the same commands at the
same steps repeats exactly.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from mavkit.failures import (ACCEL, BARO, BATTERY, GARBAGE, GPS, GYRO, INSTANCES,
                             INTERMITTENT, MAG, MOTOR, OFF, OK, SENSORS, SLOW, STUCK, TYPE_NAMES,
                             WRONG, FailureSpec, simulated)
from mavkit.geo import PX4_SITL_HOME
from mavkit.sim_params import BY_NAME

from .atmosphere import isa_altitude_m, isa_baro
from .sensors import BARO_TEMPERATURE_RANGE_DEGC, GPS_MIN_SATELLITES, FailureEffects, SensorParams

__all__ = ["MOTOR_WRONG_GAIN", "FailureChannel", "SensorFailures", "Failures", "GPS_MIN_SATELLITES"]

_SPAWN_KEY = 32
"""First spawn key of the channels' generators (the simulator's streams use 0..2, the
sensor models 16..25)."""


MOTOR_WRONG_GAIN = 0.5
"""MOTOR WRONG: the rotor turns this fraction of its command into thrust."""


class FailureChannel:
    """One reading (a tuple of floats) under a FAILURE_TYPE.

    :meth:`apply` takes each fresh sample and returns what is delivered instead, or None
    for no sample: OK the sample; OFF None; STUCK the first sample after the failure
    began, repeated; GARBAGE uniform in ``[lo, hi]`` per element; WRONG
    ``wrong_scale * value + wrong_offset`` (the scale a number or one per element); SLOW
    one sample in ``slow_factor``; DELAYED
    the sample of ``delayed_s`` earlier (None until there is one); INTERMITTENT each
    sample lost with ``drop_probability``. Setting :attr:`failure` to a new type starts it
    afresh (a repeated command changes nothing).
    """

    def __init__(self, lo, hi, wrong_offset, wrong_scale=1.0,
                 effects: FailureEffects = FailureEffects(), rng: np.random.Generator | None = None):
        self.lo, self.hi = np.asarray(lo, dtype=float), np.asarray(hi, dtype=float)
        self.wrong_offset = tuple(wrong_offset)
        self.wrong_scale = ((float(wrong_scale),) * len(self.wrong_offset)
                            if isinstance(wrong_scale, (int, float)) else tuple(wrong_scale))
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

    def configure(self, failure_type: int, wrong_scale, wrong_offset) -> None:
        """Set the failure and WRONG's scale and offset together (restarts if any changes)."""
        wrong_scale, wrong_offset = tuple(wrong_scale), tuple(wrong_offset)
        if (wrong_scale, wrong_offset) != (self.wrong_scale, self.wrong_offset):
            self.wrong_scale, self.wrong_offset = wrong_scale, wrong_offset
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
            return tuple(s * v + o for v, s, o in zip(values, self.wrong_scale, self.wrong_offset))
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

    def __init__(self, params: SensorParams = SensorParams(), seed: int = 0,
                 home_alt_m: float = PX4_SITL_HOME[2]):
        self.params = params
        keys = iter(range(_SPAWN_KEY, _SPAWN_KEY + 8))

        def channel(lo, hi, scale, offset):
            rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(next(keys),)))
            return FailureChannel(lo, hi, offset, scale, params.failure, rng)

        gyro, accel, mag, baro, gps = params.gyro, params.accel, params.mag, params.baro, params.gps
        r, a, m = gyro.range_rad_s, accel.range_m_s2, mag.range_gauss
        R, V = gps.garbage_radius_m, gps.garbage_speed_m_s
        on, oe, od = gps.wrong_offset_ned_m
        (p_lo, p_hi), (t_lo, t_hi) = baro.range_hPa, BARO_TEMPERATURE_RANGE_DEGC
        self.gyro = channel((-r,) * 3, (r,) * 3, gyro.wrong_scale, gyro.wrong_offset_rad_s)
        self.accel = channel((-a,) * 3, (a,) * 3, accel.wrong_scale, accel.wrong_offset_m_s2)
        self.mag = channel((-m,) * 3, (m,) * 3, mag.wrong_scale, mag.wrong_offset_gauss)
        self.baro = channel((p_lo, t_lo), (p_hi, t_hi), (baro.wrong_scale, 1.0),
                            (baro.wrong_offset_hPa, 0.0))
        self.gps = channel((-R, -R, -R, -V, -V, -V), (R, R, R, V, V, V), gps.wrong_scale,
                           (on, oe, od, 0.0, 0.0, 0.0))
        self.horizontal = channel((-R, -R, -V, -V), (R, R, V, V), gps.wrong_scale, (on, oe, 0.0, 0.0))
        self.vertical = channel((-R, -V), (R, V), 1.0, (0.0, 0.0))
        self.attitude = channel((-1.0,) * 4 + (-r,) * 3, (1.0,) * 4 + (r,) * 3,
                                (1.0,) * 4 + (gyro.wrong_scale,) * 3,
                                (0.0,) * 4 + tuple(gyro.wrong_offset_rad_s))
        self.by_unit = {GYRO: self.gyro, ACCEL: self.accel, MAG: self.mag, BARO: self.baro,
                        GPS: self.gps}
        # the vertical channel when it follows the GPS, or the baro (its offset as a height)
        self._vertical_gps = ((gps.wrong_scale,) * 2, (od, 0.0))
        p_home = isa_baro(home_alt_m)[0]
        self._vertical_baro = ((1.0, 1.0), (home_alt_m - isa_altitude_m(p_home + baro.wrong_offset_hPa),
                                            0.0))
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
            self.vertical.failure = OK
        elif gps != OFF:
            self.vertical.configure(gps, *self._vertical_gps)
        else:
            self.vertical.configure(baro, *self._vertical_baro)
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
        :data:`MOTOR_WRONG_GAIN`, OK 1; instance 0 = every rotor, else rotor 1 front, 2 right,
        3 back, 4 left).
    sensors : SensorFailures
    battery : sim.battery.Battery
        Its ``failure`` is set by BATTERY failures.
    schedule : iterable of mavkit.failures.FailureSpec
        Failures to inject at simulation times (:meth:`due`), in time order, command-line
        order for equal times.
    log : callable or None
        Receives one line per failure injected.
    models : sim.sensors.Sensors or None
        The sensor models, when HIL_SENSOR and HIL_GPS come from them: a sensor failure
        sets their ``failure`` too (``sensors`` then acts on the state message only).
    """

    def __init__(self, sim, sensors: SensorFailures, battery, schedule=(), log=None, models=None):
        self.sim, self.sensors, self.battery, self.log = sim, sensors, battery, log
        self.models = models
        self.motor_gain = list(sim.motor_gain)
        self._schedule = deque(sorted(schedule, key=lambda s: s.time_s))
        self.next_due_us = self._next_due_us()

    def _next_due_us(self) -> int | None:
        return round(self._schedule[0].time_s * 1e6) if self._schedule else None

    def clear_schedule(self) -> None:
        """Drop the scheduled failures not injected yet (a reset)."""
        self._schedule.clear()
        self.next_due_us = None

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
            gain = {OK: 1.0, OFF: 0.0, WRONG: MOTOR_WRONG_GAIN}[failure_type]
            for i in range(INSTANCES[MOTOR]) if instance == 0 else (instance - 1,):
                self.motor_gain[i] = gain
            self.sim.motor_gain = self.motor_gain
        elif unit == BATTERY:
            self.battery.failure = failure_type
        elif unit in SENSORS:
            self.sensors.set(unit, failure_type)
            if self.models is not None:         # the sensor models behind HIL_SENSOR / HIL_GPS
                self.models.by_unit[unit].failure = failure_type
        if self.log is not None:
            self.log(f"failure {FailureSpec(unit, instance, failure_type, time_usec * 1e-6)}")
        return True
