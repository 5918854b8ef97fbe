"""The HIL link in one process, for the failure tests: a :class:`sim.world.World` stepped as
``run_lockstep`` steps it, its datagrams decoded with pymavlink, the autopilot's frames
encoded with pymavlink."""

from __future__ import annotations

import math
import struct

from pymavlink.dialects.v20 import common as mavlink

from airframes import G_M_S2, load_airframe
from mavkit.failures import parse_failure
from sim import Simulator, State
from sim.failures import SensorFailures
from sim.hil_messages import HilEncoder, decode_datagram
from sim.world import World


def parse(datagram: bytes) -> list:
    """The messages of a datagram, with pymavlink (a fresh parser each time)."""
    return mavlink.MAVLink(None).parse_buffer(datagram) or []


def by_type(datagram: bytes) -> dict:
    return {m.get_type(): m for m in parse(datagram)}


def _comparable(value):
    if isinstance(value, list):
        return [_comparable(v) for v in value]
    return "nan" if isinstance(value, float) and math.isnan(value) else value


def fields(msg) -> dict:
    """A message's fields, NaN made comparable."""
    return {k: _comparable(v) for k, v in msg.to_dict().items()}


def int32_bits(value: int) -> float:
    return struct.unpack("<f", struct.pack("<i", value))[0]


class WorldLink:
    """``World`` + a scripted autopilot: each :meth:`step` returns the step's datagram and
    answers it with the controls (hover by default) and any extra frames."""

    def __init__(self, *fail: str, params=(), airframe="hummingbird", state_message="odometry",
                 start_ned_m=(0.0, 0.0, -10.0), velocity_ned_m_s=(0.0, 0.0, 0.0),
                 rate_frd_rad_s=(0.0, 0.0, 0.0), seed=0, sensors=None, truth=False):
        self.airframe = load_airframe(airframe)
        phys = self.airframe.physical
        self.hover_N = phys.m_kg * G_M_S2 / 4
        self.hover = self.hover_N / phys.Tmax_N
        self.sim = Simulator(self.airframe, start_hovering=True, initial_position_ned_m=start_ned_m,
                             seed=seed)
        self.sim.state = State(start_ned_m, velocity_ned_m_s, body_rate_frd_rad_s=rate_frd_rad_s,
                               thrust_N=(self.hover_N,) * 4)
        encoder = HilEncoder(state_message=state_message, failures=SensorFailures(seed=seed))
        self.log_lines: list[str] = []
        if sensors is not None:         # SensorParams: the sensor models behind HIL_SENSOR/HIL_GPS
            from sim.sensors import Sensors
            sensors = Sensors(sensors, seed=seed, imu_period_s=self.airframe.control.Ts_s)
        self.world = World(self.sim, encoder, [parse_failure(s) for s in fail], params,
                           log=self.log_lines.append, sensors=sensors, truth=truth)
        self.mav = mavlink.MAVLink(None, 1, mavlink.MAV_COMP_ID_AUTOPILOT1)
        self.Ts_us = round(self.airframe.control.Ts_s * 1e6)
        self.time_usec = 0

    def step(self, before: bytes = b"", after: bytes = b"", controls=None) -> bytes:
        """One lockstep step: the datagram of ``time_usec``; then the autopilot's datagram
        ``before + HIL_ACTUATOR_CONTROLS + after`` is handled and the step advanced."""
        datagram = self.world.datagram(self.time_usec)
        controls = [self.hover] * 4 if controls is None else list(controls)
        answer = self.mav.hil_actuator_controls_encode(self.time_usec, controls + [0.0] * 12, 129,
                                                       1).pack(self.mav)
        commands = []
        _, answers = decode_datagram(before + answer + after, commands)
        self.world.handle(commands)
        self.world.advance(answers[0][1])
        self.time_usec += self.Ts_us
        return datagram

    def run(self, n: int, **kw) -> list[bytes]:
        return [self.step(**kw) for _ in range(n)]

    # ---- the autopilot's frames ------------------------------------------------------------

    def inject(self, unit: int, failure_type: int, instance: int = 0, target=(0, 0),
               command=mavlink.MAV_CMD_INJECT_FAILURE, params=None) -> bytes:
        p = params if params is not None else (unit, failure_type, instance, 0, 0, 0, 0)
        return self.mav.command_long_encode(*target, command, 0, *p).pack(self.mav)

    def param_set(self, name: str, value: float, param_type=mavlink.MAV_PARAM_TYPE_REAL32,
                  target=(0, 0)) -> bytes:
        return self.mav.param_set_encode(*target, name.encode(), value, param_type).pack(self.mav)
