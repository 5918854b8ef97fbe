"""Telemetry: what the vehicle streams, and what REQUEST_MESSAGE can ask for.

Streams run on the autopilot's clock (simulation time) at PX4-like default
rates (gcs-expectations.md §3, mavsdk-contract.md §6); SET_MESSAGE_INTERVAL
changes them. With the wall telemetry clock (:data:`TELEMETRY_CLOCKS`, docs/sitl.md
*Telemetry clock*) each stream is also capped at its rate in wall time, so that a
client decoding every frame keeps up however fast the simulation runs; what the cap
holds back still goes to the .tlog. Every builder turns the vehicle's current state
into messages and can also be called once, for REQUEST_MESSAGE.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

from ..commander import actions as A
from ..commander.failures import TYPE_OFF
from ..vehicle import Vehicle
from .dialect import mavlink as mav
from .translate import (actuator_controls, euler_to_quaternion, ned_to_geodetic, sector_mirror,
                        sector_status_fields)

GYRO, ACCEL, MAG = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO, mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
                    mav.MAV_SYS_STATUS_SENSOR_3D_MAG)
BARO, GPS = mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE, mav.MAV_SYS_STATUS_SENSOR_GPS
SENSORS = GYRO | ACCEL | MAG | BARO | GPS
PREARM = mav.MAV_SYS_STATUS_PREARM_CHECK
BATTERY, GEOFENCE, LOGGING = (mav.MAV_SYS_STATUS_SENSOR_BATTERY, mav.MAV_SYS_STATUS_GEOFENCE,
                              mav.MAV_SYS_STATUS_LOGGING)
SENSOR_UNITS = ((GYRO, 0), (ACCEL, 1), (MAG, 2), (BARO, 3), (GPS, 4))
"""SYS_STATUS sensor bit and FAILURE_UNIT of each simulated sensor."""

CHARGE_STATE = {A.WARNING_NONE: mav.MAV_BATTERY_CHARGE_STATE_OK, A.WARNING_LOW: mav.MAV_BATTERY_CHARGE_STATE_LOW,
                A.WARNING_CRITICAL: mav.MAV_BATTERY_CHARGE_STATE_CRITICAL,
                A.WARNING_EMERGENCY: mav.MAV_BATTERY_CHARGE_STATE_EMERGENCY,
                A.WARNING_FAILED: mav.MAV_BATTERY_CHARGE_STATE_FAILED}
"""PX4's BATTERY_STATUS stream: the warning level as MAV_BATTERY_CHARGE_STATE."""
FAILURES_SENT = 8

DEFAULT_RATES_HZ = {
    "HEARTBEAT": 1.0, "SYS_STATUS": 1.0, "EXTENDED_SYS_STATE": 1.0, "GLOBAL_POSITION_INT": 5.0,
    "LOCAL_POSITION_NED": 10.0, "ATTITUDE": 10.0, "ATTITUDE_QUATERNION": 10.0, "VFR_HUD": 4.0,
    "GPS_RAW_INT": 1.0, "HOME_POSITION": 0.5, "BATTERY_STATUS": 0.5, "MISSION_CURRENT": 1.0,
    "CURRENT_MODE": 0.5, "POSITION_TARGET_LOCAL_NED": 10.0, "FAILSAFE_STATUS": 1.0,
    "ESTIMATOR_STATUS": 1.0, "ODOMETRY": 10.0,
}
"""Streamed by default; SECTOR_STABILITY_STATUS runs at the SEC_RATE_HZ parameter.
ESTIMATOR_STATUS and ODOMETRY (of the estimate) only while flying the estimator."""

ON_REQUEST = ("SCALED_IMU", "HIGHRES_IMU", "ACTUATOR_OUTPUT_STATUS", "HIL_STATE_QUATERNION")
"""Streams that are off until SET_MESSAGE_INTERVAL asks for them (PX4 scripts do, e.g.
MAVSDK's ``set_rate_imu``, ``set_rate_scaled_imu``, ``set_rate_actuator_output_status``,
``set_rate_ground_truth``: HIL_STATE_QUATERNION is the simulator's truth)."""

LOG_RATES_HZ = {"HIL_STATE_QUATERNION": 10.0, "ODOMETRY": 10.0}
"""Written to the .tlog whatever the clients asked for (docs/sitl.md, *Telemetry logs*): the
truth and the estimate, for `sectorpilot report`; a link stream at least as fast is logged
instead."""

_POSE_DIAGONAL = (0, 6, 11, 15, 18, 20)
"""ODOMETRY's covariances: the upper triangle of a 6 x 6 matrix, row-major; its diagonal."""

G_M_S2 = 9.80665
"""Standard gravity (PX4's CONSTANTS_ONE_G): SCALED_IMU's milli-g."""

FIRMWARE_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | mav.FIRMWARE_VERSION_TYPE_DEV
"""Announced as 1.15.0 dev: QGroundControl's PX4 plugin warns below 1.4.1 and nags
about updates for official (255) versions (gcs-expectations.md §5.9)."""

CAPABILITIES = (mav.MAV_PROTOCOL_CAPABILITY_MISSION_INT | mav.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
                | mav.MAV_PROTOCOL_CAPABILITY_MAVLINK2
                | mav.MAV_PROTOCOL_CAPABILITY_MISSION_FENCE | mav.MAV_PROTOCOL_CAPABILITY_MISSION_RALLY
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED
                | mav.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_GLOBAL_INT
                | mav.MAV_PROTOCOL_CAPABILITY_SET_ATTITUDE_TARGET)


TELEMETRY_CLOCKS = ("sim", "wall", "auto")
"""``--telemetry-clock``: stream rates in simulation time (PX4's), capped in wall time too,
or the cap while the simulation runs faster than :data:`AUTO_WALL_ABOVE` times real time."""

AUTO_WALL_ABOVE, AUTO_SIM_BELOW = 20.0, 15.0
"""``auto``: the wall cap goes on once the simulation has run faster than 20x real time over
a :data:`AUTO_WINDOW_S` window, and off again below 15x (hysteresis). --speed N up to 15 is
paced below both (sim rates, as PX4); --speed max runs far above (wall)."""

AUTO_WINDOW_S = 1.0


@dataclass
class Stream:
    interval_us: int                        # 0 = off
    default_us: int
    build: Callable[[], list]
    next_us: int = 0
    next_wall_s: float = 0.0                # the wall cap's next slot


class Scheduler:
    """Which streams are due at a simulation time, and, under the wall clock, which of those
    may go to the links now (:meth:`due_split`).

    ``clock`` is one of :data:`TELEMETRY_CLOCKS`; ``wall_s`` the wall clock (seconds,
    monotonic; injected by tests); ``log_capped``: build what the cap holds back too, for
    the .tlog."""

    def __init__(self, clock: str = "sim", wall_s: Callable[[], float] = time.monotonic,
                 log_capped: bool = False):
        if clock not in TELEMETRY_CLOCKS:
            raise ValueError(f"telemetry clock must be one of {', '.join(TELEMETRY_CLOCKS)}, got {clock!r}")
        self.streams: dict[str, Stream] = {}
        self.clock, self.wall_s, self.log_capped = clock, wall_s, log_capped
        self.capped = clock == "wall"       # the wall cap is on now
        self._window: tuple[float, int] | None = None    # (wall s, sim us) where the auto window began

    def add(self, name: str, rate_hz: float, build: Callable[[], list]) -> None:
        interval = _interval_us(rate_hz)
        self.streams[name] = Stream(interval, interval, build)

    def set_interval(self, name: str, interval_us: int) -> None:
        """SET_MESSAGE_INTERVAL semantics: 0 = default, -1 = off, else microseconds."""
        stream = self.streams[name]
        stream.interval_us = stream.default_us if interval_us == 0 else max(interval_us, 0)

    def reset(self) -> None:
        for stream in self.streams.values():
            stream.next_us = 0

    def restore_defaults(self) -> None:
        """Every stream back at its default interval (SET_MESSAGE_INTERVAL forgotten, the
        requested streams off), due at once (a vehicle reset: as at boot)."""
        for stream in self.streams.values():
            stream.interval_us = stream.default_us
        self.reset()

    def due(self, now_us: int) -> list:
        messages = []
        for stream in self.streams.values():
            if stream.interval_us and now_us >= stream.next_us:
                # keep the cadence; after a jump (restart, stall) start again from now
                stream.next_us = max(stream.next_us + stream.interval_us, now_us)
                messages.extend(stream.build())
        return messages

    def due_split(self, now_us: int) -> tuple[list, list]:
        """(for the links, for the .tlog only): the streams due at ``now_us`` of simulation
        time; under the wall cap a due stream goes to the links only if its interval has
        passed in wall time since its last slot there, half an interval of jitter allowed (so
        at most one message per interval of wall time on average, exactly the rate when the
        simulation is faster, and every one at real time or slower),
        else, with ``log_capped``, to the .tlog only."""
        if self.clock == "auto":
            self._judge(now_us)
        if not self.capped:
            return self.due(now_us), []
        send: list = []
        logged: list = []
        wall = None
        for stream in self.streams.values():
            if stream.interval_us and now_us >= stream.next_us:
                stream.next_us = max(stream.next_us + stream.interval_us, now_us)
                if wall is None:
                    wall = self.wall_s()
                interval_s = stream.interval_us * 1e-6
                # half an interval early is on time: at real time, wall-clock jitter must not
                # hold a frame back (the cadence still averages the rate at most)
                if wall >= stream.next_wall_s - 0.5 * interval_s:
                    stream.next_wall_s = max(stream.next_wall_s + interval_s, wall)
                    send.extend(stream.build())
                elif self.log_capped:
                    logged.extend(stream.build())
        return send, logged

    def _judge(self, now_us: int) -> None:
        """``auto``: the simulation's speed over the last window turns the cap on or off."""
        wall = self.wall_s()
        if self._window is None or now_us < self._window[1]:
            self._window = (wall, now_us)
            return
        elapsed = wall - self._window[0]
        if elapsed < AUTO_WINDOW_S:
            return
        speed = (now_us - self._window[1]) * 1e-6 / elapsed
        self.capped = speed > (AUTO_SIM_BELOW if self.capped else AUTO_WALL_ABOVE)
        self._window = (wall, now_us)


def _interval_us(rate_hz: float) -> int:
    return int(round(1e6 / rate_hz)) if rate_hz > 0 else 0


def _i32(value: float) -> int:
    return int(max(-2**31, min(2**31 - 1, round(value))))


def _i16(value: float) -> int:
    """An int16 field: rounded, clamped; 0 for a non-finite value."""
    return int(max(-32768, min(32767, round(value)))) if math.isfinite(value) else 0


class VehicleTelemetry:
    """Builders for every message the vehicle sends on its own."""

    def __init__(self, vehicle: Vehicle, autopilot_type: int, latest_sensor: Callable[[type], object],
                 logging: bool = False, truth: Callable[[], object] = lambda: None):
        self.vehicle = vehicle
        self.truth = truth                          # the simulator's latest HIL_STATE_QUATERNION
        self.autopilot_type = autopilot_type
        self.latest_sensor = latest_sensor          # latest HIL_GPS / HIL_SENSOR from the simulator
        self.logging = logging                      # a .tlog is written (SYS_STATUS LOGGING)

    @property
    def time_boot_ms(self) -> int:
        t = self.vehicle.time_us
        return 0 if t is None else t // 1000

    def builders(self) -> dict[str, Callable[[], list]]:
        """Message name -> builder, for the streams and for REQUEST_MESSAGE."""
        return {
            "HEARTBEAT": self.heartbeat, "SYS_STATUS": self.sys_status,
            "EXTENDED_SYS_STATE": self.extended_sys_state,
            "GLOBAL_POSITION_INT": self.global_position_int,
            "LOCAL_POSITION_NED": self.local_position_ned, "ATTITUDE": self.attitude,
            "ATTITUDE_QUATERNION": self.attitude_quaternion, "VFR_HUD": self.vfr_hud,
            "GPS_RAW_INT": self.gps_raw_int, "HOME_POSITION": self.home_position,
            "BATTERY_STATUS": self.battery_status, "MISSION_CURRENT": self.mission_current,
            "CURRENT_MODE": self.current_mode, "AUTOPILOT_VERSION": self.autopilot_version,
            "POSITION_TARGET_LOCAL_NED": self.position_target_local_ned,
            "SECTOR_STABILITY_STATUS": self.sector, "FAILSAFE_STATUS": self.failsafe_status,
            "SCALED_IMU": self.scaled_imu, "HIGHRES_IMU": self.highres_imu,
            "ACTUATOR_OUTPUT_STATUS": self.actuator_output_status,
            "ESTIMATOR_STATUS": self.estimator_status, "ODOMETRY": self.odometry,
            "HIL_STATE_QUATERNION": self.ground_truth,
        }

    # -- identity and health ------------------------------------------------------------------
    def heartbeat(self) -> list:
        """PX4's system_status: ACTIVE armed, CRITICAL armed in a failsafe, FLIGHT_TERMINATION
        in termination, STANDBY disarmed (CRITICAL/UNINIT without simulator data)."""
        v = self.vehicle
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if v.armed else 0)
        if v.armed:
            status = mav.MAV_STATE_CRITICAL if v.in_failsafe or not v.sensors_healthy else mav.MAV_STATE_ACTIVE
        else:
            status = mav.MAV_STATE_STANDBY if v.sensors_healthy else mav.MAV_STATE_UNINIT
        if v.commander.terminated:
            status = mav.MAV_STATE_FLIGHT_TERMINATION
        return [mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, self.autopilot_type, base,
                                              v.custom_mode, status, 3)]

    def sys_status(self) -> list:
        """Sensor health from what the state source can still trust and the failures injected
        OFF; the battery (present once the simulator reports one, unhealthy when it stops);
        pre-arm checks; the geofence (present while GF_ACTION is set); logging (the .tlog)."""
        v, c = self.vehicle, self.vehicle.commander
        present = SENSORS | PREARM
        health = 0
        if v.sensors_healthy and v.uses_estimator:
            ok = _estimator_health(v.estimator.status())
        elif v.sensors_healthy:
            valid = v.valid
            ok = {GYRO: valid.attitude, ACCEL: valid.attitude, MAG: True, BARO: valid.vertical,
                  GPS: valid.horizontal_position}
        if v.sensors_healthy:
            for bit, unit in SENSOR_UNITS:
                if ok[bit] and c.failures.active(unit) != TYPE_OFF:
                    health |= bit
            if v.prearm_ok:
                health |= PREARM
        battery = c.battery
        if battery.present:
            present |= BATTERY
            health |= 0 if battery.unhealthy else BATTERY
        if c.config.gf_action != A.GF_NONE:
            present |= GEOFENCE
            health |= 0 if c.flags.geofence_breached else GEOFENCE
        if self.logging:
            present |= LOGGING
            health |= LOGGING
        voltage, current, remaining = _battery_fields(battery.reading)
        return [mav.MAVLink_sys_status_message(present, present, health, 0, voltage, current,
                                               remaining, 0, 0, 0, 0, 0, 0)]

    def extended_sys_state(self) -> list:
        return [mav.MAVLink_extended_sys_state_message(mav.MAV_VTOL_STATE_UNDEFINED,
                                                       self.vehicle.landed_state)]

    def autopilot_version(self) -> list:
        uid = 0x5EC7_0000 + self.vehicle.sysid
        return [mav.MAVLink_autopilot_version_message(
            CAPABILITIES | (mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
                            if self.autopilot_type == mav.MAV_AUTOPILOT_PX4
                            else mav.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_C_CAST),
            FIRMWARE_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0, uid)]

    # -- position and attitude ----------------------------------------------------------------
    def _geodetic(self):
        s = self.vehicle.state
        return ned_to_geodetic(*s.zeta_ned_m, self.vehicle.origin)

    def global_position_int(self) -> list:
        s = self.vehicle.state
        if s is None:
            return []
        lat, lon, alt = self._geodetic()
        vn, ve, vd = s.v_I_ned_m_s
        hdg = int(round(math.degrees(s.eta_rad[2]) % 360.0 * 100)) % 36000
        return [mav.MAVLink_global_position_int_message(
            self.time_boot_ms, _i32(lat * 1e7), _i32(lon * 1e7), _i32(alt * 1000),
            _i32((self.vehicle.navigator.home.down_m - s.zeta_ned_m[2]) * 1000),   # above home
            int(round(vn * 100)), int(round(ve * 100)),
            int(round(vd * 100)), hdg)]

    def local_position_ned(self) -> list:
        s = self.vehicle.state
        if s is None:
            return []
        (x, y, z), (vx, vy, vz) = s.zeta_ned_m, s.v_I_ned_m_s
        return [mav.MAVLink_local_position_ned_message(self.time_boot_ms, x, y, z, vx, vy, vz)]

    def attitude(self) -> list:
        s = self.vehicle.state
        if s is None:
            return []
        (r, p, y), (wr, wp, wy) = s.eta_rad, s.w_frd_rad_s
        return [mav.MAVLink_attitude_message(self.time_boot_ms, r, p, y, wr, wp, wy)]

    def attitude_quaternion(self) -> list:
        s = self.vehicle.state
        if s is None:
            return []
        q = euler_to_quaternion(*s.eta_rad)
        return [mav.MAVLink_attitude_quaternion_message(self.time_boot_ms, *q, *s.w_frd_rad_s)]

    def position_target_local_ned(self) -> list:
        """The conditioned setpoint zeta_d, psi_d the controller tracks (while armed)."""
        out = self.vehicle.output
        if out is None or not self.vehicle.armed:
            return []
        (x, y, z), (vx, vy, vz) = out.zeta_d_ned_m, out.v_d_ned_m_s
        ignore_accel = 0b111000000 | (1 << 11)                   # no acceleration, no yaw rate
        return [mav.MAVLink_position_target_local_ned_message(
            self.time_boot_ms, mav.MAV_FRAME_LOCAL_NED, ignore_accel, x, y, z, vx, vy, vz,
            0.0, 0.0, 0.0, out.psi_d_rad, 0.0)]

    def vfr_hud(self) -> list:
        s = self.vehicle.state
        if s is None:
            return []
        vn, ve, vd = s.v_I_ned_m_s
        ground = math.hypot(vn, ve)
        heading = int(round(math.degrees(s.eta_rad[2]))) % 360
        throttle = int(round(100 * self.vehicle.throttle_fraction))
        return [mav.MAVLink_vfr_hud_message(ground, ground, heading, throttle, self._geodetic()[2], -vd)]

    def gps_raw_int(self) -> list:
        gps = self.latest_sensor(mav.MAVLink_hil_gps_message)
        if gps is None:
            return []
        return [mav.MAVLink_gps_raw_int_message(gps.time_usec, gps.fix_type, gps.lat, gps.lon, gps.alt,
                                                gps.eph, gps.epv, gps.vel, gps.cog,
                                                gps.satellites_visible)]

    # -- sensors and outputs --------------------------------------------------------------------
    def highres_imu(self) -> list:
        """HIGHRES_IMU: the simulator's latest HIL_SENSOR as it came (SI units, body FRD)."""
        h = self.latest_sensor(mav.MAVLink_hil_sensor_message)
        if h is None:
            return []
        return [mav.MAVLink_highres_imu_message(
            h.time_usec, h.xacc, h.yacc, h.zacc, h.xgyro, h.ygyro, h.zgyro, h.xmag, h.ymag, h.zmag,
            h.abs_pressure, h.diff_pressure, h.pressure_alt, h.temperature, h.fields_updated & 0xFFFF, 0)]

    def scaled_imu(self) -> list:
        """SCALED_IMU: the same sample in its integer units (mG, mrad/s, mgauss, cdegC)."""
        h = self.latest_sensor(mav.MAVLink_hil_sensor_message)
        if h is None:
            return []
        acc = [_i16(v / G_M_S2 * 1000.0) for v in (h.xacc, h.yacc, h.zacc)]
        gyro = [_i16(v * 1000.0) for v in (h.xgyro, h.ygyro, h.zgyro)]
        mag = [_i16(v * 1000.0) for v in (h.xmag, h.ymag, h.zmag)]
        return [mav.MAVLink_scaled_imu_message(h.time_usec // 1000, *acc, *gyro, *mag,
                                               _i16(h.temperature * 100.0))]

    def actuator_output_status(self) -> list:
        """ACTUATOR_OUTPUT_STATUS: the four rotor thrust commands as fractions of Tmax (the
        HIL_ACTUATOR_CONTROLS values; 0 disarmed), ``active`` the number of outputs (PX4)."""
        outputs = actuator_controls(self.vehicle.thrust_cmd_N, self.vehicle.config.Tmax_N)[:4]
        return [mav.MAVLink_actuator_output_status_message(self.vehicle.time_us or 0, len(outputs),
                                                           outputs + [0.0] * 28)]

    # -- the estimate and the truth -------------------------------------------------------------
    def estimator_status(self) -> list:
        """ESTIMATOR_STATUS as PX4's EKF2 sends it (flags = solution status, sqrt test ratios,
        accuracies); nothing while flying ground truth."""
        v = self.vehicle
        if not v.uses_estimator or v.time_us is None:
            return []
        st = v.estimator.status()
        return [mav.MAVLink_estimator_status_message(
            v.time_us, int(st.flags), st.vel_test_ratio, st.pos_horiz_test_ratio,
            st.pos_vert_test_ratio, st.mag_test_ratio, math.nan, math.nan,
            st.pos_horiz_accuracy_m, st.pos_vert_accuracy_m)]

    def odometry(self) -> list:
        """ODOMETRY of the estimate, as PX4's: pose in LOCAL_NED, velocity and rates in
        BODY_FRD, the diagonal covariances (position, attitude; velocity) of the filter,
        reset_counter, estimator type AUTOPILOT; nothing while flying ground truth."""
        v = self.vehicle
        if not v.uses_estimator or v.time_us is None:
            return []
        st = v.estimator.status()
        P = st.covariance
        w, x, y, z = st.quaternion_wxyz
        vb = _ned_to_body((w, x, y, z), st.v_I_ned_m_s)
        pose = [0.0] * 21
        for i, k in zip(_POSE_DIAGONAL, (6, 7, 8, 0, 1, 2)):
            pose[i] = float(P[k, k])
        velocity = [0.0] * 21
        for i, k in zip(_POSE_DIAGONAL[:3], (3, 4, 5)):
            velocity[i] = float(P[k, k])
        for i in _POSE_DIAGONAL[3:]:
            velocity[i] = math.nan                  # the body rates' variance: not estimated
        return [mav.MAVLink_odometry_message(
            v.time_us, mav.MAV_FRAME_LOCAL_NED, mav.MAV_FRAME_BODY_FRD, *st.zeta_ned_m,
            [w, x, y, z], *vb, *st.w_frd_rad_s, pose, velocity, st.reset_counter & 0xFF,
            mav.MAV_ESTIMATOR_TYPE_AUTOPILOT, 0)]

    def ground_truth(self) -> list:
        """HIL_STATE_QUATERNION: the simulator's true state of the latest step, as it sent it
        (PX4 SITL's ground truth; MAVSDK ``telemetry.ground_truth()``)."""
        t = self.truth()
        if t is None:
            return []
        cls = mav.MAVLink_hil_state_quaternion_message
        return [cls(*(getattr(t, name) for name in cls.fieldnames))]

    def home_position(self) -> list:
        if not self.vehicle.home_valid:
            return []               # PX4: no home before the first valid global position
        lat, lon, alt = self.vehicle.home
        x, y, z = self.vehicle.navigator.home.ned_m.tolist()
        return [mav.MAVLink_home_position_message(_i32(lat * 1e7), _i32(lon * 1e7), _i32(alt * 1000),
                                                  x, y, z, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0,
                                                  (self.vehicle.time_us or 0))]

    def battery_status(self) -> list:
        """The simulator's battery as the vehicle classifies it (charge_state from BAT_*_THR);
        unknown values (no report yet) as MAVLink's unknowns."""
        battery = self.vehicle.commander.battery
        b = battery.reading
        voltage, current, remaining = _battery_fields(b)
        cells = [65535] * 10
        cells[0] = min(voltage, 65534) if voltage != 65535 else 65535
        consumed = int(round(b.consumed_mAh)) if b is not None and b.consumed_mAh is not None else -1
        if b is None:
            state = mav.MAV_BATTERY_CHARGE_STATE_UNDEFINED
        elif battery.unhealthy:
            state = mav.MAV_BATTERY_CHARGE_STATE_UNHEALTHY
        else:
            state = CHARGE_STATE.get(battery.warning, mav.MAV_BATTERY_CHARGE_STATE_UNDEFINED)
        return [mav.MAVLink_battery_status_message(
            0, mav.MAV_BATTERY_FUNCTION_ALL, mav.MAV_BATTERY_TYPE_LIPO, 32767, cells,
            current, consumed, -1, remaining, 0, state)]

    def failsafe_status(self) -> list:
        """FAILSAFE_STATUS (dialect, 62001): the failsafe state and the injected failures."""
        v = self.vehicle
        c = v.commander
        fs = c.failsafe
        failures = c.failures.all()
        shown = failures[:FAILURES_SENT]
        pad = [0] * (FAILURES_SENT - len(shown))
        delay = fs.delay_s if fs.delayed_action is not A.Action.NONE else math.nan
        return [mav.MAVLink_failsafe_status_message(
            self.time_boot_ms, int(fs.selected), int(fs.delayed_action), delay, int(fs.cause),
            c.conditions, v.intended_custom_mode, int(fs.user_takeover_active), len(failures),
            [f.unit for f in shown] + pad, [f.type for f in shown] + pad,
            [f.instance for f in shown] + pad)]

    # -- modes and missions -------------------------------------------------------------------
    def mission_current(self) -> list:
        seq, total, state = self.vehicle.mission_progress()
        return [mav.MAVLink_mission_current_message(seq, total, state)]

    def current_mode(self) -> list:
        v = self.vehicle
        return [mav.MAVLink_current_mode_message(v.standard_mode, v.custom_mode, v.intended_custom_mode)]

    def available_modes(self, index: int) -> list:
        """AVAILABLE_MODES for a 1-based index, or every mode for index 0."""
        modes = self.vehicle.available_modes()
        picks = range(1, len(modes) + 1) if index == 0 else [index]
        return [mav.MAVLink_available_modes_message(len(modes), i, m.standard_mode, m.custom_mode,
                                                    m.properties, m.name.encode())
                for i in picks if 1 <= i <= len(modes) for m in [modes[i - 1]]]

    # -- sector stability ---------------------------------------------------------------------
    def sector(self) -> list:
        """SECTOR_STABILITY_STATUS per loop and the NAMED_VALUE_FLOAT mirror, always (IDLE for
        the loops that are not running, e.g. on the ground)."""
        t = self.time_boot_ms
        messages = []
        for report in self.vehicle.sector_reports():
            messages.append(mav.MAVLink_sector_stability_status_message(
                time_boot_ms=t, **sector_status_fields(report)))
            for name, value in sector_mirror(report):
                messages.append(mav.MAVLink_named_value_float_message(t, name.encode(), value))
        return messages


def _estimator_health(st) -> dict[int, bool]:
    """SYS_STATUS sensor health from the estimator's: the IMU's (gyro also needs a valid
    attitude), the magnetometer's and barometer's, and GPS healthy only while its position
    is fused and the horizontal position valid (MAVSDK's global and local position OK)."""
    h = st.health
    imu = h["imu"].healthy
    return {GYRO: imu and st.attitude_valid, ACCEL: imu, MAG: h["mag"].healthy,
            BARO: h["baro"].healthy,
            GPS: h["gps"].healthy and st.gps_fusion and st.pos_horiz_valid}


def _ned_to_body(q, v):
    """``v`` (NED) in body FRD for the attitude ``q`` = [w, x, y, z]: R(q)^T v."""
    w, x, y, z = q
    vn, ve, vd = v
    return ((1 - 2 * (y * y + z * z)) * vn + 2 * (x * y + w * z) * ve + 2 * (x * z - w * y) * vd,
            2 * (x * y - w * z) * vn + (1 - 2 * (x * x + z * z)) * ve + 2 * (y * z + w * x) * vd,
            2 * (x * z + w * y) * vn + 2 * (y * z - w * x) * ve + (1 - 2 * (x * x + y * y)) * vd)


def _battery_fields(b) -> tuple[int, int, int]:
    """(voltage mV, current cA, remaining %) of SYS_STATUS/BATTERY_STATUS; unknowns as MAVLink's."""
    if b is None:
        return 65535, -1, -1
    voltage = 65535 if b.voltage_V is None else max(0, min(int(round(b.voltage_V * 1000)), 65534))
    current = -1 if b.current_A is None else int(round(b.current_A * 100))
    remaining = -1 if b.remaining is None else max(0, min(int(round(b.remaining * 100)), 100))
    return voltage, current, remaining


def statustext(severity: int, text: str, chunk_id: int) -> list:
    """STATUSTEXT, split into 50-character chunks (MAVLink 2 id/chunk_seq) when longer."""
    data = text.encode("utf-8", "replace")
    chunks = [data[i:i + 50] for i in range(0, len(data), 50)] or [b""]
    if len(chunks) == 1:
        return [mav.MAVLink_statustext_message(severity, chunks[0], 0, 0)]
    return [mav.MAVLink_statustext_message(severity, c, chunk_id, i) for i, c in enumerate(chunks)]
