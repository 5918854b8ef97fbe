"""Helpers shared by the ground-station client tests (pymavlink side)."""

from __future__ import annotations

import math
import threading
import time

from pymavlink import mavutil
from pymavlink.dialects.v20 import all as M  # noqa: F401 (the tests import it from here)

from tests.sitl.conftest import recv

from tests.estimate_bounds import (ESTIMATE_H_M, ESTIMATE_SPREAD_H_M, ESTIMATE_SPREAD_V_M,  # noqa: F401
                                   ESTIMATE_V_M)  # (re-exported)
"""How far the estimate may be from the truth, horizontally and vertically, within
``tests.estimate_bounds.WINDOW_S`` (600 s) of a SITL start or reset with seed 0 (the
fixtures' seed): the GPS receiver model's own largest error over that window, computed from
``sim.sensors`` (tests/estimate_bounds.py); the estimate follows the receiver (docs/estimation.md
section 6). A true position asserted against a setpoint gets these added when the vehicle flies
its estimate (the default)."""

ESTIMATE_TILT_DEG = 2.5
"""How far the estimated roll or pitch may be from the truth: the largest error measured over
twelve paper flights on the estimator (`benchmarks/bench_verify.py --errors 0-5`, seeds 0-5,
both airframes; docs/verification.md), an accelerometer bias the filter cannot tell from a
tilt until the vehicle manoeuvres. A true attitude asserted against a commanded one gets it
added when the vehicle flies its estimate."""

CLIENT_SPEED = "10"
"""Faster than real time but slow enough that a Python client keeps up with the telemetry."""

SHARED_SPEED = "8"
"""The speed of the session's shared STARMAC vehicle (``shared_sitl``): the MAVSDK flows'
(their offboard setpoints and sleeps are wall-clock) and the pymavlink clients' alike, so
that they all share one vehicle."""


def listen(port: int, source_system: int = 255, source_component: int = 0):
    """A pymavlink client on a port the vehicle sends to, after the vehicle's first heartbeat."""
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=source_system,
                                      source_component=source_component)
    recv(conn, "HEARTBEAT", condition=lambda m: m.get_srcSystem() == 1 and m.get_srcComponent() == 1)
    conn.target_system, conn.target_component = 1, 1
    return conn


def command(conn, cmd: int, *params: float, timeout_s: float = 10.0):
    """COMMAND_LONG and its COMMAND_ACK."""
    p = list(params) + [0.0] * (7 - len(params))
    conn.mav.command_long_send(1, 1, cmd, 0, *p)
    return recv(conn, "COMMAND_ACK", timeout_s, lambda m: m.command == cmd)


def relative_alt_m(conn, timeout_s: float = 10.0) -> float:
    return recv(conn, "GLOBAL_POSITION_INT", timeout_s).relative_alt / 1000.0


def wait_until(conn, kind: str, condition, timeout_s: float, what: str):
    """The first message of ``kind`` satisfying ``condition`` (an AssertionError naming ``what``)."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        msg = conn.recv_match(type=kind, blocking=True, timeout=0.5)
        if msg is not None:
            last = msg
            if condition(msg):
                return msg
    raise AssertionError(f"{what}: not within {timeout_s} s (last {kind}: {last})")


def angle_error(a: float, b: float) -> float:
    return abs((a - b + math.pi) % (2 * math.pi) - math.pi)


class Heartbeats:
    """MAV_TYPE_GCS heartbeats from ``conn`` at ``rate_hz`` of wall time, until :meth:`stop`."""

    def __init__(self, conn, rate_hz: float = 20.0):
        self.conn, self.period_s = conn, 1.0 / rate_hz
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            self.conn.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_GCS, mavutil.mavlink.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            self._stop.wait(self.period_s)

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(2.0)


class QgcLink:
    """A pymavlink link that introduces itself as QGroundControl does: system 255, component
    190 (MISSIONPLANNER), listening on ``port``, and a GCS heartbeat at most once a second
    (:meth:`heartbeat`, called from the reading loop)."""

    def __init__(self, port: int):
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255,
                                               source_component=M.MAV_COMP_ID_MISSIONPLANNER)
        self.mav = self.conn.mav
        self._last_hb = 0.0

    def heartbeat(self) -> None:
        now = time.monotonic()
        if now - self._last_hb >= 1.0:
            self._last_hb = now
            self.mav.heartbeat_send(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, M.MAV_MODE_MANUAL_ARMED, 0,
                                    M.MAV_STATE_ACTIVE)
