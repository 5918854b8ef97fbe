"""Where the controller's state comes from, and which parts of it can be trusted.

Two state sources (parameter/option ``state-source``): ``ground-truth`` flies on the
simulator's state message (ODOMETRY: the truth, with the paper's digital effects and
with the fields a failed sensor can no longer observe set to NaN), ``estimator`` on the
estimate built from the simulated sensors (``autopilot.estimation``). Either way each
control step yields an :class:`Estimate`: the :class:`~autopilot.core.VehicleState` the
controller flies (a part that is not valid holds its last valid value) and a
:class:`Validity` the navigator and the failsafes read (PX4's attitude / local velocity
/ local position / altitude validity).

:class:`GroundTruthSource` is the ``ground-truth`` source: it turns the state message's
NaN fields into validity flags and holds the last valid values, so that every step has a
state to fly and the node always answers the step.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from mavkit.geo import geodetic_to_ned

from .core import VehicleState


class Validity(NamedTuple):
    """Which parts of the state can be trusted (PX4: attitude, v_xy_valid, xy_valid, z_valid)."""

    attitude: bool = True               # eta and the body rates
    horizontal_velocity: bool = True    # v_I north, east
    horizontal_position: bool = True    # zeta north, east
    vertical: bool = True               # zeta down and v_I down

    @property
    def all(self) -> bool:
        return self.attitude and self.horizontal_velocity and self.horizontal_position and self.vertical


ALL_VALID = Validity()

VALIDITY = {(a, hv, hp, v): Validity(a, hv, hp, v) for a in (True, False) for hv in (True, False)
            for hp in (True, False) for v in (True, False)}
VALIDITY[True, True, True, True] = ALL_VALID
"""Every combination, built once (``VALIDITY[attitude, horizontal_velocity, horizontal_position,
vertical]``): a step never allocates one."""


class Estimate(NamedTuple):
    """One control step's state, as flown, and what of it is valid."""

    state: VehicleState
    valid: Validity = ALL_VALID


def quaternion_to_euler(w: float, x: float, y: float, z: float) -> tuple[float, float, float]:
    """[w, x, y, z] -> (roll, pitch, yaw), 3-2-1."""
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = math.asin(max(-1.0, min(1.0, 2.0 * (w * y - z * x))))
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return roll, pitch, yaw


def _finite(*values: float) -> bool:
    s = sum(values)
    return s - s == 0.0                 # NaN and inf propagate; a finite sum: all finite


class GroundTruthSource:
    """The ``ground-truth`` state source: the simulator's state message -> :class:`Estimate`.

    A field group with a NaN (or a quaternion that is not one) is invalid and flies on its
    last valid value (zeros before the first one): horizontal position (x, y), horizontal
    velocity (vx, vy), vertical (z and vz together), attitude (q and the body rates).
    """

    def __init__(self):
        self._xy = (0.0, 0.0)
        self._vxy = (0.0, 0.0)
        self._zvz = (0.0, 0.0)
        self._eta = (0.0, 0.0, 0.0)
        self._w = (0.0, 0.0, 0.0)

    def from_odometry(self, msg) -> Estimate:
        """ODOMETRY (frame LOCAL_NED, velocity NED)."""
        x, y, z, vx, vy, vz = msg.x, msg.y, msg.z, msg.vx, msg.vy, msg.vz
        q = msg.q
        p, r, yr = msg.rollspeed, msg.pitchspeed, msg.yawspeed
        if _finite(x, y, z, vx, vy, vz, q[0], q[1], q[2], q[3], p, r, yr) and _unit(q):
            self._xy, self._vxy, self._zvz = (x, y), (vx, vy), (z, vz)
            eta = self._eta = quaternion_to_euler(*q)
            self._w = (p, r, yr)
            return Estimate(VehicleState(np.array([x, y, z]), np.array([vx, vy, vz]),
                                         np.array(eta), np.array([p, r, yr])), ALL_VALID)
        hp = _finite(x, y)
        if hp:
            self._xy = (x, y)
        hv = _finite(vx, vy)
        if hv:
            self._vxy = (vx, vy)
        vert = _finite(z, vz)
        if vert:
            self._zvz = (z, vz)
        att = self._attitude(q, p, r, yr)
        (x, y), (vx, vy), (z, vz) = self._xy, self._vxy, self._zvz
        return Estimate(VehicleState(np.array([x, y, z]), np.array([vx, vy, vz]),
                                     np.array(self._eta), np.array(self._w)),
                        VALIDITY[att, hv, hp, vert])

    def from_hil_state_quaternion(self, msg, home: tuple[float, float, float]) -> Estimate:
        """HIL_STATE_QUATERNION (degE7, mm, cm/s): only the attitude can be NaN."""
        q = msg.attitude_quaternion
        att = self._attitude(q, msg.rollspeed, msg.pitchspeed, msg.yawspeed)
        north, east, down = geodetic_to_ned(msg.lat * 1e-7, msg.lon * 1e-7, msg.alt * 1e-3, home)
        self._xy, self._vxy, self._zvz = (north, east), (msg.vx * 0.01, msg.vy * 0.01), (down, msg.vz * 0.01)
        state = VehicleState(np.array([north, east, down]),
                             np.array([msg.vx, msg.vy, msg.vz]) * 0.01,
                             np.array(self._eta), np.array(self._w))
        return Estimate(state, ALL_VALID if att else VALIDITY[False, True, True, True])

    def _attitude(self, q, p: float, r: float, yr: float) -> bool:
        if _finite(q[0], q[1], q[2], q[3], p, r, yr) and _unit(q):
            self._eta = quaternion_to_euler(*q)
            self._w = (p, r, yr)
            return True
        return False


def _unit(q) -> bool:
    return abs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1.0) <= 1e-3


GYRO_BITS, ACCEL_BITS, MAG_BITS = 0b111000, 0b111, 0b111000000
PRESSURE_ALT_BIT = 1 << 11
"""HIL_SENSOR ``fields_updated``: the bits of each sensor the estimator reads."""
HIL_GPS_SPEED_ACCURACY_M_S = 0.25
"""HIL_GPS has no speed accuracy; PX4's simulator_mavlink takes 0.25 m/s."""
_UNKNOWN_DOP = 65535


class EstimatorSource:
    """The ``estimator`` state source: each HIL_SENSOR (with the HIL_GPS of its step) steps
    :class:`autopilot.estimation.Estimator` and yields the :class:`Estimate` it flies.

    A sensor whose bits are clear in ``fields_updated`` (or whose fields are not finite)
    gave no sample; HIL_GPS is read in the local NED frame of ``home`` (the NED origin).
    A repeated time_usec (a re-sent datagram) returns the previous estimate without
    stepping the filter again; a time going backwards (a simulator restart) resets it.
    """

    def __init__(self, estimator, home: tuple[float, float, float]):
        """``estimator``: the Estimator, or a function returning it (built at first use)."""
        self._estimator = estimator
        self.home = home
        self.time_us: int | None = None
        self.last: Estimate | None = None

    @property
    def estimator(self):
        e = self._estimator
        return e() if callable(e) else e

    def reset(self) -> None:
        self.estimator.reset()
        self.time_us = self.last = None

    def step(self, time_us: int, sensor, gps=None) -> Estimate:
        if self.time_us is not None:
            if time_us == self.time_us and self.last is not None:
                return self.last
            if time_us < self.time_us:
                self.reset()
        self.time_us = time_us
        bits = sensor.fields_updated
        s = sensor
        gyro = (s.xgyro, s.ygyro, s.zgyro) if bits & GYRO_BITS == GYRO_BITS else None
        if gyro is not None and not _finite(*gyro):
            gyro = None
        accel = (s.xacc, s.yacc, s.zacc) if bits & ACCEL_BITS == ACCEL_BITS else None
        if accel is not None and not _finite(*accel):
            accel = None
        mag = (s.xmag, s.ymag, s.zmag) if bits & MAG_BITS == MAG_BITS else None
        if mag is not None and not _finite(*mag):
            mag = None
        baro = s.pressure_alt if bits & PRESSURE_ALT_BIT and _finite(s.pressure_alt) else None
        est = self.estimator
        state = est.step(time_us * 1e-6, gyro, accel, mag, baro,
                         None if gps is None else self.gps_fix(gps))
        self.last = Estimate(state, est.validity())
        return self.last

    def gps_fix(self, gps):
        """HIL_GPS -> :class:`autopilot.estimation.GpsFix` in the local NED frame (eph/epv cm -> m;
        65535, unknown, as infinite)."""
        from .estimation import GpsFix

        position = geodetic_to_ned(gps.lat * 1e-7, gps.lon * 1e-7, gps.alt * 1e-3, self.home)
        eph = math.inf if gps.eph == _UNKNOWN_DOP else gps.eph * 0.01
        epv = math.inf if gps.epv == _UNKNOWN_DOP else gps.epv * 0.01
        return GpsFix(position, (gps.vn * 0.01, gps.ve * 0.01, gps.vd * 0.01), gps.fix_type,
                      gps.satellites_visible, eph, epv, HIL_GPS_SPEED_ACCURACY_M_S)
