"""The MAVLink 2 frames of the HIL link (``docs/hil-link.md``), without sockets.

Encoding: :class:`HilEncoder` turns one :class:`sim.Measurement` into the
datagram of a lockstep step (HIL_SENSOR, the state message, HIL_GPS at 5 Hz), with
the sensor failures of :class:`sim.failures.SensorFailures` applied, and packs the
world's other frames (BATTERY_STATUS, COMMAND_ACK, PARAM_VALUE).
Decoding: :func:`decode_datagram` returns the HIL_ACTUATOR_CONTROLS answers of a
received datagram, and collects its commands to the world (COMMAND_LONG, PARAM_SET).

The frame codec is ``mavkit.frames`` (shared with the autopilot) over
``pymavlink.dialects.v20.common``: frames are packed with the message classes'
own struct layouts, no message objects on the hot path. :data:`FROM_AUTOPILOT`
splits the autopilot's datagrams into the ``(msgid, payload)`` of their
CRC-checked frames of any common message; the answers are read from those
(without building message objects), and the commands to the world come out of
the same split, to be built with ``mavkit.frames.MessageLayout`` off the answer's
path (:class:`sim.world.World`).
"""

from __future__ import annotations

import math
import struct
from typing import NamedTuple

from pymavlink.dialects.v20 import common as mavlink

from mavkit.failures import OK
from mavkit.frames import FrameEncoder, FrameSplitter, crc_extras
from mavkit.geo import PX4_SITL_HOME, ned_to_geodetic

from .atmosphere import isa_altitude_m, isa_baro
from .attitude import ned_to_body
from .failures import SensorFailures
from .measurement import Measurement
from .sensors import (GPS_FIX_3D, GPS_FIX_NONE, GPS_MIN_SATELLITES, GPS_NO_FIX_ACCURACY_M,
                      SensorReadings)

__all__ = ["SYSTEM_ID", "COMPONENT_ID", "STATE_MESSAGES", "GPS_PERIOD_US", "FIELDS_UPDATED",
           "EARTH_FIELD_NED_GAUSS", "STANDARD_GRAVITY_M_S2", "Home", "HilEncoder", "isa_baro",
           "FROM_AUTOPILOT", "WORLD_COMMANDS", "decode_datagram", "clamp_controls"]

SYSTEM_ID = 1
COMPONENT_ID = mavlink.MAV_COMP_ID_SYSTEM_CONTROL
STATE_MESSAGES = ("odometry", "hil_state_quaternion")
GPS_PERIOD_US = 200_000
ACCEL_UPDATED, GYRO_UPDATED, MAG_UPDATED, BARO_UPDATED = 0b111, 0b111000, 0b111000000, 0b1101000000000
FIELDS_UPDATED = ACCEL_UPDATED | GYRO_UPDATED | MAG_UPDATED | BARO_UPDATED
"""accel | gyro | mag | baro (abs_pressure, pressure_alt, temperature) = 7167."""

EARTH_FIELD_NED_GAUSS = (0.214, 0.011, 0.430)
"""Fixed earth magnetic field, NED: about the WMM field at Zurich (0.48 G, inclination 63.5 deg,
declination 3 deg). The same for every ``--home``."""

STANDARD_GRAVITY_M_S2 = 9.80665
"""The g of the unit mG (HIL_STATE_QUATERNION accelerations)."""

GPS_EPH = GPS_EPV = 100
"""HDOP and VDOP x 100 (1.0); PX4 reads the same numbers as accuracy in cm (1 m)."""
GPS_NO_FIX_DOP = round(GPS_NO_FIX_ACCURACY_M * 100)
"""HDOP and VDOP x 100 without a fix: 100, read by PX4 as 100 m (``sensor_gps_sim``)."""
_NAN3 = (math.nan,) * 3

_ODOMETRY = mavlink.MAVLink_odometry_message
_ODOMETRY_HEAD = struct.Struct("<Q13f")
_ODOMETRY_TAIL = struct.pack("<42fBBBBb", *(math.nan,) * 42, mavlink.MAV_FRAME_LOCAL_NED,
                             mavlink.MAV_FRAME_LOCAL_NED, 0, mavlink.MAV_ESTIMATOR_TYPE_MOCAP, 0)
"""ODOMETRY after the body rates: covariances unknown (NaN), frame_id and child_frame_id
LOCAL_NED, reset_counter 0, estimator MOCAP, quality 0 (unset)."""
_ACTUATOR_ID = mavlink.MAVLink_hil_actuator_controls_message.id
_ACTUATOR_HEAD = struct.Struct("<Q8x4f")
"""The start of HIL_ACTUATOR_CONTROLS on the wire: time_usec, (flags), controls[0..3]."""

FROM_AUTOPILOT = FrameSplitter(crc_extras(mavlink.mavlink_map.values()))
"""Splits the autopilot's datagrams: ``(msgid, payload)`` of each frame of a common
message whose CRC is right; frames of other messages are skipped."""

WORLD_COMMANDS = frozenset((mavlink.MAVLink_command_long_message.id,
                            mavlink.MAVLink_param_set_message.id))
"""The autopilot's commands to the world on this link (MAV_CMD_INJECT_FAILURE, SIM_* PARAM_SET)."""


class Home(NamedTuple):
    """Geodetic position of the NED origin: latitude and longitude in degrees, altitude m AMSL
    (a ``(lat, lon, alt)`` tuple for ``mavkit.geo``); PX4 SITL's home by default."""

    lat_deg: float = PX4_SITL_HOME[0]
    lon_deg: float = PX4_SITL_HOME[1]
    alt_m: float = PX4_SITL_HOME[2]


def _int(value: float, lo: int, hi: int) -> int:
    """``value`` rounded and saturated to an integer field's range."""
    return min(max(round(value), lo), hi)


def _i16(value: float) -> int:
    return _int(value, -32768, 32767)


def _i32(value: float) -> int:
    return _int(value, -2147483648, 2147483647)


class HilEncoder:
    """Encodes the datagram of each lockstep step from one :class:`sim.Measurement`.

    Parameters
    ----------
    home : Home
        Geodetic position of the NED origin (GPS, HIL_STATE_QUATERNION, baro).
    state_message : str
        ``"odometry"`` or ``"hil_state_quaternion"`` (:data:`STATE_MESSAGES`).
    writer : mavkit.frames.FrameEncoder
        Source ids and sequence counter of the frames (default :data:`SYSTEM_ID`,
        :data:`COMPONENT_ID`).
    failures : sim.failures.SensorFailures
        The sensor failures (and SIM_GPS_USED) applied to what is sent; while none is
        active the datagram is encoded straight from the measurement.
    """

    def __init__(self, home: Home = Home(), state_message: str = "odometry",
                 writer: FrameEncoder | None = None, failures: SensorFailures | None = None):
        if state_message not in STATE_MESSAGES:
            raise ValueError(f"state message must be one of {', '.join(STATE_MESSAGES)}, "
                             f"got {state_message!r}")
        self.home, self.state_message = home, state_message
        self.writer = writer or FrameEncoder(SYSTEM_ID, COMPONENT_ID)
        self.failures = failures if failures is not None else SensorFailures(home_alt_m=home.alt_m)
        self._state = self.odometry if state_message == "odometry" else self.hil_state_quaternion
        self._gps_slot = -1

    def datagram(self, time_usec: int, m: Measurement, wind_ned_m_s=(0.0, 0.0, 0.0),
                 readings: SensorReadings | None = None, truth: Measurement | None = None) -> bytes:
        """HIL_SENSOR + the state message + HIL_GPS, then HIL_STATE_QUATERNION of ``truth``
        if given (and the state message is ODOMETRY).

        Without ``readings`` HIL_SENSOR and HIL_GPS are encoded from ``m`` (HIL_GPS at the
        first step of each :data:`GPS_PERIOD_US` slot of sim time, so at t = 0, 0.2 s, ...);
        with ``readings`` (:meth:`sim.sensors.Sensors.sample`) from the sensor models:
        HIL_SENSOR with the bits of the sensors that delivered, HIL_GPS when the receiver
        delivers a fix (its rate and latency)."""
        if readings is not None:
            data = self._sensor_datagram(time_usec, m, readings, wind_ned_m_s)
        elif self.failures.active:
            data = self._failed_datagram(time_usec, m, wind_ned_m_s)
        else:
            data = self.hil_sensor(time_usec, m) + self._state(time_usec, m, wind_ned_m_s)
            if self._gps_due(time_usec):
                data += self.hil_gps(time_usec, m)
        if truth is not None and self.state_message == "odometry":
            data += self.hil_state_quaternion(time_usec, truth, wind_ned_m_s)
        return data

    def _sensor_datagram(self, t: int, m: Measurement, r: SensorReadings, wind_ned_m_s) -> bytes:
        """HIL_SENSOR and HIL_GPS from the sensor models' readings (their own failures,
        noise and latency), the state message from ``m`` through the state channels of
        :attr:`failures`."""
        bits = 0
        accel, gyro, mag, baro = r.accel_frd_m_s2, r.gyro_frd_rad_s, r.mag_frd_gauss, r.baro
        if accel is None:
            accel = _NAN3
        else:
            bits |= ACCEL_UPDATED
        if gyro is None:
            gyro = _NAN3
        else:
            bits |= GYRO_UPDATED
        if mag is None:
            mag = _NAN3
        else:
            bits |= MAG_UPDATED
        if baro is None:
            pressure_hPa = alt_m = temperature_degC = math.nan
        else:
            bits |= BARO_UPDATED
            pressure_hPa, temperature_degC, alt_m = (baro.pressure_hPa, baro.temperature_degC,
                                                     baro.pressure_alt_m)
        data = self.writer.frame(mavlink.MAVLink_hil_sensor_message, t, *accel, *gyro, *mag,
                                 pressure_hPa, 0.0, alt_m, temperature_degC, bits, 0)
        f = self.failures
        if self.state_message != "odometry":
            data += self.hil_state_quaternion(t, m, wind_ned_m_s)
        elif f.active:
            head = _ODOMETRY_HEAD.pack(t, *f.state(t, m.position_ned_m, m.quaternion_wxyz,
                                                   m.velocity_ned_m_s, m.body_rate_frd_rad_s))
            data += self.writer.frame_payload(_ODOMETRY, head + _ODOMETRY_TAIL)
        else:
            data += self.odometry(t, m)
        if r.gps is not None:
            data += self.gps_reading(t, r.gps)
        return data

    def gps_reading(self, time_usec: int, gps) -> bytes:
        """HIL_GPS id 0 of a :class:`sim.sensors.GpsReading` delivered at ``time_usec``: its
        position (degE7, mm AMSL), NED velocity and ground speed (cm/s), course, fix type,
        satellites, and its accuracies as eph/epv in cm (PX4 reads them as metres x 100)."""
        lat, lon, alt_m = ned_to_geodetic(*gps.position_ned_m, self.home)
        vn, ve, vd = gps.velocity_ned_m_s
        vel_cm_s = _int(100.0 * math.hypot(vn, ve), 0, 65534)
        cog_cdeg = 65535 if vel_cm_s == 0 else round(100.0 * math.degrees(math.atan2(ve, vn))) % 36000
        return self.writer.frame(mavlink.MAVLink_hil_gps_message, time_usec,
                                 _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt_m * 1000.0),
                                 _int(gps.eph_m * 100.0, 0, 65535), _int(gps.epv_m * 100.0, 0, 65535),
                                 vel_cm_s, _i16(vn * 100.0), _i16(ve * 100.0), _i16(vd * 100.0),
                                 cog_cdeg, gps.fix_type, _int(gps.satellites_used, 0, 255), 0, 0)

    def _gps_due(self, time_usec: int) -> bool:
        slot = time_usec // GPS_PERIOD_US
        if slot == self._gps_slot:
            return False
        self._gps_slot = slot
        return True

    def _failed_datagram(self, time_usec: int, m: Measurement, wind_ned_m_s) -> bytes:
        """:meth:`datagram` through the failure channels: a sensor without a sample has its
        HIL_SENSOR fields NaN and their ``fields_updated`` bits cleared, no HIL_GPS is sent
        without a fix sample, and ODOMETRY carries :meth:`SensorFailures.state`.
        HIL_STATE_QUATERNION is never corrupted."""
        f, t = self.failures, time_usec
        bits = 0
        accel = f.accel.apply(t, m.specific_force_frd_m_s2)
        if accel is None:
            accel = _NAN3
        else:
            bits |= ACCEL_UPDATED
        gyro = f.gyro.apply(t, m.body_rate_frd_rad_s)
        if gyro is None:
            gyro = _NAN3
        else:
            bits |= GYRO_UPDATED
        mag = f.mag.apply(t, ned_to_body(*m.quaternion_wxyz, *EARTH_FIELD_NED_GAUSS))
        if mag is None:
            mag = _NAN3
        else:
            bits |= MAG_UPDATED
        alt_m = self.home.alt_m - m.position_ned_m[2]
        baro = f.baro.apply(t, isa_baro(alt_m))
        if baro is None:
            pressure_hPa = alt_m = temperature_degC = math.nan
        else:
            bits |= BARO_UPDATED
            pressure_hPa, temperature_degC = baro
            if f.baro.failure != OK:           # the altitude of the pressure sent
                alt_m = isa_altitude_m(pressure_hPa)
        data = self.writer.frame(mavlink.MAVLink_hil_sensor_message, t, *accel, *gyro, *mag,
                                 pressure_hPa, 0.0, alt_m, temperature_degC, bits, 0)
        if self.state_message == "odometry":
            head = _ODOMETRY_HEAD.pack(t, *f.state(t, m.position_ned_m, m.quaternion_wxyz,
                                                   m.velocity_ned_m_s, m.body_rate_frd_rad_s))
            data += self.writer.frame_payload(_ODOMETRY, head + _ODOMETRY_TAIL)
        else:
            data += self.hil_state_quaternion(t, m, wind_ned_m_s)
        if self._gps_due(t):
            fix = f.gps.apply(t, (*m.position_ned_m, *m.velocity_ned_m_s))
            if fix is not None:
                data += self._gps(t, fix[:3], fix[3:])
        return data

    def hil_sensor(self, time_usec: int, m: Measurement) -> bytes:
        """HIL_SENSOR id 0: specific force and gyro (body FRD), mag, ISA baro."""
        mag = ned_to_body(*m.quaternion_wxyz, *EARTH_FIELD_NED_GAUSS)
        alt_m = self.home.alt_m - m.position_ned_m[2]
        pressure_hPa, temperature_degC = isa_baro(alt_m)
        return self.writer.frame(mavlink.MAVLink_hil_sensor_message, time_usec,
                                 *m.specific_force_frd_m_s2, *m.body_rate_frd_rad_s, *mag,
                                 pressure_hPa, 0.0, alt_m, temperature_degC, FIELDS_UPDATED, 0)

    def odometry(self, time_usec: int, m: Measurement, wind_ned_m_s=None) -> bytes:
        """ODOMETRY: pose in MAV_FRAME_LOCAL_NED, velocity NED (child frame LOCAL_NED),
        body rates, covariances unknown (NaN), estimator MOCAP."""
        head = _ODOMETRY_HEAD.pack(time_usec, *m.position_ned_m, *m.quaternion_wxyz,
                                   *m.velocity_ned_m_s, *m.body_rate_frd_rad_s)
        return self.writer.frame_payload(_ODOMETRY, head + _ODOMETRY_TAIL)

    def hil_state_quaternion(self, time_usec: int, m: Measurement,
                             wind_ned_m_s=(0.0, 0.0, 0.0)) -> bytes:
        """HIL_STATE_QUATERNION: degE7 / mm position, cm/s NED velocity, airspeed
        ``|v - wind|``, specific force in mG."""
        lat, lon, alt_m = ned_to_geodetic(*m.position_ned_m, self.home)
        vn, ve, vd = m.velocity_ned_m_s
        airspeed_cm_s = _int(100.0 * math.dist((vn, ve, vd), wind_ned_m_s), 0, 65535)
        f = 1000.0 / STANDARD_GRAVITY_M_S2
        fx, fy, fz = m.specific_force_frd_m_s2
        return self.writer.frame(mavlink.MAVLink_hil_state_quaternion_message, time_usec,
                                 *m.quaternion_wxyz, *m.body_rate_frd_rad_s,
                                 _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt_m * 1000.0),
                                 _i16(vn * 100.0), _i16(ve * 100.0), _i16(vd * 100.0),
                                 airspeed_cm_s, airspeed_cm_s, _i16(fx * f), _i16(fy * f),
                                 _i16(fz * f))

    def hil_gps(self, time_usec: int, m: Measurement) -> bytes:
        """HIL_GPS id 0: 3D fix, degE7 / mm MSL, cm/s NED velocity and ground speed,
        course over ground (unknown below 1 cm/s); satellites SIM_GPS_USED, below 4 no
        fix (fix_type 0, HDOP/VDOP 100)."""
        return self._gps(time_usec, m.position_ned_m, m.velocity_ned_m_s)

    def _gps(self, time_usec: int, position_ned_m, velocity_ned_m_s) -> bytes:
        lat, lon, alt_m = ned_to_geodetic(*position_ned_m, self.home)
        vn, ve, vd = velocity_ned_m_s
        vel_cm_s = _int(100.0 * math.hypot(vn, ve), 0, 65534)
        cog_cdeg = 65535 if vel_cm_s == 0 else round(100.0 * math.degrees(math.atan2(ve, vn))) % 36000
        satellites = self.failures.gps_satellites
        if satellites >= GPS_MIN_SATELLITES:
            fix, eph, epv = GPS_FIX_3D, GPS_EPH, GPS_EPV
        else:
            fix, eph, epv = GPS_FIX_NONE, GPS_NO_FIX_DOP, GPS_NO_FIX_DOP
        return self.writer.frame(mavlink.MAVLink_hil_gps_message, time_usec,
                                 _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt_m * 1000.0),
                                 eph, epv, vel_cm_s, _i16(vn * 100.0), _i16(ve * 100.0),
                                 _i16(vd * 100.0), cog_cdeg, fix, satellites, 0, 0)

    # ---- the world's answers ---------------------------------------------------------------

    def battery_status(self, reading) -> bytes:
        """BATTERY_STATUS id 0 of a :class:`sim.battery.BatteryReading`: the pack voltage in
        voltages[0] (mV; the other cells UINT16_MAX), current cA, consumed mAh, remaining %;
        temperature, energy and time remaining unknown; charge_state 0 (the autopilot
        classifies it with BAT_*_THR)."""
        mV = _int(reading.voltage_V * 1000.0, 0, 65534)
        return self.writer.frame(mavlink.MAVLink_battery_status_message,
                                 _i32(reading.consumed_mAh), -1, 32767, mV, *(65535,) * 9,
                                 _i16(reading.current_A * 100.0), 0,
                                 mavlink.MAV_BATTERY_FUNCTION_ALL, mavlink.MAV_BATTERY_TYPE_LIPO,
                                 _int(reading.remaining_pct, 0, 100), 0,
                                 mavlink.MAV_BATTERY_CHARGE_STATE_UNDEFINED, 0, 0, 0, 0, 0, 0)

    def command_ack(self, command: int, result: int) -> bytes:
        """COMMAND_ACK of ``command`` (to system/component 0: the link has one peer)."""
        return self.writer.frame(mavlink.MAVLink_command_ack_message, command, result, 0, 0, 0, 0)

    def param_value(self, name: str, value: float, param_type: int, count: int, index: int) -> bytes:
        """PARAM_VALUE of a simulator parameter (``value`` already encoded for the wire)."""
        return self.writer.frame(mavlink.MAVLink_param_value_message, value, count, index,
                                 name.encode("ascii"), param_type)


def decode_datagram(data: bytes, commands: list | None = None):
    """``(valid, answers)`` of a datagram from the autopilot (split by :data:`FROM_AUTOPILOT`).

    ``valid`` is True if at least one frame is a message of the common dialect
    with a correct CRC; ``answers`` lists ``(time_usec, controls[0..3])`` of its
    valid HIL_ACTUATOR_CONTROLS frames. The ``(msgid, payload)`` of its
    :data:`WORLD_COMMANDS` frames are appended to ``commands``, if given, in datagram
    order. Signatures are not verified. Never raises on any bytes.
    """
    frames, answers = FROM_AUTOPILOT.split(data), []
    for msgid, payload in frames:
        if msgid == _ACTUATOR_ID:
            if len(payload) < _ACTUATOR_HEAD.size:      # zero-truncated by MAVLink 2
                payload = payload.ljust(_ACTUATOR_HEAD.size, b"\0")
            fields = _ACTUATOR_HEAD.unpack_from(payload)
            answers.append((fields[0], fields[1:]))
        elif msgid in WORLD_COMMANDS and commands is not None:
            commands.append((msgid, payload))
    return bool(frames), answers


def clamp_controls(controls):
    """``(clamped, changed)``: each of the 4 controls saturated to [0, 1], NaN -> 0."""
    c0, c1, c2, c3 = controls
    if 0.0 <= c0 <= 1.0 and 0.0 <= c1 <= 1.0 and 0.0 <= c2 <= 1.0 and 0.0 <= c3 <= 1.0:
        return controls, False
    return tuple(min(max(c, 0.0), 1.0) if c == c else 0.0 for c in controls), True
