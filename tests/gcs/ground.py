"""Helpers for the ground-tool tests: the installed ``sectorpilot`` script, a SITL on free
ports with an independent pymavlink listener on an extra ``--gcs`` port, and the
simulator's record CSV (the true trajectory)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import pytest

from gcs_tools.launcher import free_udp_port
from gcs_tools.pytest_plugin import SitlHandle
from mavkit.geo import PX4_SITL_HOME
from tests.clients.common import ESTIMATE_H_M, ESTIMATE_SPREAD_H_M, ESTIMATE_SPREAD_V_M, ESTIMATE_V_M

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))
SPEED = "10"
HOME = PX4_SITL_HOME


def sectorpilot(*args, timeout=180, cwd=None) -> subprocess.CompletedProcess:
    proc = subprocess.run([SECTORPILOT, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, cwd=cwd, env={**os.environ, "MPLBACKEND": "Agg"})
    print(f"$ sectorpilot {' '.join(map(str, args))} -> {proc.returncode}\n{proc.stdout}{proc.stderr}")
    return proc


def assert_one_line_error(proc, status: int = 2, contains: str = "") -> None:
    assert proc.returncode == status, (proc.returncode, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr and lines[0].startswith("sectorpilot ")
    assert contains in lines[0], lines[0]


class Listener:
    """pymavlink on the vehicle's extra GCS link: the latest message of each type (and
    SECTOR_STABILITY_STATUS per loop), independent of MAVSDK."""

    def __init__(self, port: int):
        from pymavlink import mavutil

        from autopilot.mavlink.dialect import use_dialect

        use_dialect()
        self.port = port
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="sectorpilot")
        self.latest: dict[str, object] = {}
        self.history: dict[str, list] = {}
        self._stop = False
        self._since_ms: float | None = None
        self._lock = threading.Lock()
        self._synced = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop:
            msg = self.conn.recv_match(blocking=True, timeout=0.2)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "SECTOR_STABILITY_STATUS":
                kind = f"SECTOR_STABILITY_STATUS[{msg.loop}]"
            with self._lock:
                if self._since_ms is not None:
                    if kind != "ATTITUDE" or msg.time_boot_ms < self._since_ms:
                        continue        # sent before the reset: another test's
                    self._since_ms = None
                    self._synced.set()
                self.latest[kind] = msg
                self.history.setdefault(kind, []).append((time.monotonic(), msg))

    def forget_before(self, time_s: float, timeout_s: float = 30.0) -> None:
        """Forget every message and ignore those still arriving from before simulation time
        ``time_s`` (a reset's): from the first ATTITUDE stamped at or after it on, the link
        (one ordered UDP stream) carries only what the vehicle sent since."""
        with self._lock:
            self.latest.clear()
            self.history.clear()
            self._synced.clear()
            self._since_ms = time_s * 1e3
        if not self._synced.wait(timeout_s):
            raise AssertionError(f"listener: no ATTITUDE from t = {time_s:g} s on within {timeout_s} s")

    def get(self, kind: str, timeout_s: float = 10.0):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self._lock:
                if kind in self.latest:
                    return self.latest[kind]
            time.sleep(0.05)
        raise AssertionError(f"listener: no {kind} within {timeout_s} s")

    def seen(self, kind: str, condition, since: float = -math.inf) -> bool:
        """Any ``kind`` received (at ``time.monotonic()`` >= ``since``) meeting ``condition``."""
        with self._lock:
            return any(condition(m) for t, m in self.history.get(kind, []) if t >= since)

    def close(self) -> None:
        self._stop = True
        self._thread.join(2)
        self.conn.close()


@dataclass
class Vehicle:
    handle: SitlHandle
    connect: str
    listener: Listener

    def truth(self) -> list[dict[str, float]]:
        """The true trajectory since the test's reset (the simulator's record)."""
        return self.handle.truth()


@pytest.fixture(scope="session")
def gcs_listener():
    """The session's listener, on the extra GCS port of every shared ground-tool vehicle."""
    listener = Listener(free_udp_port())
    yield listener
    listener.close()


def shared_vehicle(sitl_pool, listener: Listener, **options) -> Vehicle:
    """The session's shared SITL with these options (``SitlOptions`` fields) and an extra GCS
    link to ``listener``, reset at rest at the origin with its parameters as at start, the
    listener holding only what the vehicle sent since the reset, the true trajectory recorded."""
    handle = sitl_pool(log_dir=None, record=True, gcs=[f"127.0.0.1:{listener.port}"], **options)
    listener.forget_before(handle.reset_time_s)
    return Vehicle(handle, handle.api_url, listener)


@pytest.fixture
def vehicle(sitl_pool, gcs_listener):
    """The ground tools' shared SITL: the Hummingbird at speed 10 on the estimator."""
    # the estimator, the default: true positions are asserted with near_truth (the
    # estimate's own error added); the ground tools' reports of where the vehicle is
    # (LOCAL_POSITION_NED) are the estimate, to the controller's tolerances
    return shared_vehicle(sitl_pool, gcs_listener, airframe="hummingbird", speed=SPEED,
                          state_source="estimator")


def near_truth(row: dict[str, float], ned: tuple[float, float, float], tol_m: float,
               from_home: bool = False) -> bool:
    """A true position (a record row) within ``tol_m`` of ``ned`` (m), the estimate's own
    error (``ESTIMATE_H_M`` horizontally, ``ESTIMATE_V_M`` vertically) added: the vehicle
    flies its estimate, so the truth is off the setpoint by as much as the estimate is. A
    point ``from_home`` (``fly goto N E D``) is off by the estimate's change since arming,
    where home was set (``ESTIMATE_SPREAD_H_M``, ``ESTIMATE_SPREAD_V_M``)."""
    h, v = (ESTIMATE_SPREAD_H_M, ESTIMATE_SPREAD_V_M) if from_home else (ESTIMATE_H_M, ESTIMATE_V_M)
    return (math.hypot(row["north"] - ned[0], row["east"] - ned[1]) < tol_m + h
            and abs(row["down"] - ned[2]) < tol_m + v)


def from_home(listener: Listener) -> tuple[float, float, float]:
    """The vehicle's position in metres from its home (north, east, down), from its
    GLOBAL_POSITION_INT and HOME_POSITION: the frame of ``sectorpilot fly goto N E D``. Home is
    set at arming where the estimate then stood, off LOCAL_POSITION_NED's origin."""
    from mavkit.geo import geodetic_to_ned

    g, h = listener.get("GLOBAL_POSITION_INT"), listener.get("HOME_POSITION")
    return geodetic_to_ned(g.lat / 1e7, g.lon / 1e7, g.alt / 1e3,
                           (h.latitude / 1e7, h.longitude / 1e7, h.altitude / 1e3))


def local_ned(listener: Listener) -> tuple[float, float, float]:
    m = listener.get("LOCAL_POSITION_NED")
    return m.x, m.y, m.z
