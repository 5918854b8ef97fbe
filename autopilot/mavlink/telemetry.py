"""Telemetry streams, scheduled on the autopilot's clock (simulation time).

Each stream has an interval and a builder that turns the vehicle's current
state into messages. :class:`Scheduler` says which are due at a time; the node
packs and sends them.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

from ..vehicle import Vehicle
from .dialect import mavlink as mav
from .translate import sector_mirror, sector_status_fields

SENSORS = (mav.MAV_SYS_STATUS_SENSOR_3D_GYRO | mav.MAV_SYS_STATUS_SENSOR_3D_ACCEL
           | mav.MAV_SYS_STATUS_SENSOR_3D_MAG | mav.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE
           | mav.MAV_SYS_STATUS_SENSOR_GPS)
PREARM = mav.MAV_SYS_STATUS_PREARM_CHECK
PX4_POSCTL = 3 << 16        # PX4 custom_mode: main mode POSCTL


@dataclass
class Stream:
    interval_us: int                        # 0 = off
    build: Callable[[], list]
    next_us: int = 0


class Scheduler:
    def __init__(self):
        self.streams: dict[str, Stream] = {}

    def add(self, name: str, rate_hz: float, build: Callable[[], list]) -> None:
        self.streams[name] = Stream(_interval_us(rate_hz), build)

    def set_rate(self, name: str, rate_hz: float) -> None:
        self.streams[name].interval_us = _interval_us(rate_hz)

    def reset(self) -> None:
        for stream in self.streams.values():
            stream.next_us = 0

    def due(self, now_us: int) -> list:
        messages = []
        for stream in self.streams.values():
            if stream.interval_us and now_us >= stream.next_us:
                # keep the cadence; after a jump (restart, stall) start again from now
                stream.next_us = max(stream.next_us + stream.interval_us, now_us)
                messages.extend(stream.build())
        return messages


def _interval_us(rate_hz: float) -> int:
    return int(round(1e6 / rate_hz)) if rate_hz > 0 else 0


class VehicleTelemetry:
    """Builders for the vehicle's streams (issue-4 set: identity, health, state, sector)."""

    def __init__(self, vehicle: Vehicle, autopilot_type: int = mav.MAV_AUTOPILOT_PX4):
        self.vehicle = vehicle
        self.autopilot_type = autopilot_type

    @property
    def time_boot_ms(self) -> int:
        t = self.vehicle.time_us
        return 0 if t is None else t // 1000

    def heartbeat(self) -> list:
        v = self.vehicle
        base = mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED | (mav.MAV_MODE_FLAG_SAFETY_ARMED if v.armed else 0)
        status = mav.MAV_STATE_ACTIVE if v.armed else mav.MAV_STATE_STANDBY
        if not v.sensors_healthy:
            status = mav.MAV_STATE_CRITICAL if v.armed else mav.MAV_STATE_UNINIT
        return [mav.MAVLink_heartbeat_message(mav.MAV_TYPE_QUADROTOR, self.autopilot_type, base,
                                              PX4_POSCTL, status, 3)]

    def sys_status(self) -> list:
        healthy = self.vehicle.sensors_healthy
        health = (SENSORS | PREARM) if healthy else 0
        return [mav.MAVLink_sys_status_message(SENSORS | PREARM, SENSORS | PREARM, health, 0,
                                               12600, -1, -1, 0, 0, 0, 0, 0, 0)]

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

    def sector(self) -> list:
        """SECTOR_STABILITY_STATUS per loop and the NAMED_VALUE_FLOAT mirror."""
        if not self.vehicle.armed:
            return []
        t = self.time_boot_ms
        messages = []
        for report in self.vehicle.sector_reports():
            messages.append(mav.MAVLink_sector_stability_status_message(
                time_boot_ms=t, **sector_status_fields(report)))
            for name, value in sector_mirror(report):
                messages.append(mav.MAVLink_named_value_float_message(t, name.encode(), value))
        return messages


def statustext(severity: int, text: str, chunk_id: int) -> list:
    """STATUSTEXT, split into 50-character chunks (MAVLink 2 id/chunk_seq) when longer."""
    data = text.encode("utf-8", "replace")
    chunks = [data[i:i + 50] for i in range(0, len(data), 50)] or [b""]
    if len(chunks) == 1:
        return [mav.MAVLink_statustext_message(severity, chunks[0], 0, 0)]
    return [mav.MAVLink_statustext_message(severity, c, chunk_id, i) for i, c in enumerate(chunks)]

