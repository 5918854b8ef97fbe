"""Helpers for the ground-tool tests: the installed ``sectorpilot`` script, a SITL on free
ports with an independent pymavlink listener on an extra ``--gcs`` port, and the
simulator's record CSV (the true trajectory)."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from gcs_tools.launcher import Sitl, SitlOptions, free_udp_port
from mavkit.geo import PX4_SITL_HOME
from tests.clients.common import ESTIMATE_H_M, ESTIMATE_V_M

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
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="sectorpilot")
        self.latest: dict[str, object] = {}
        self.history: dict[str, list] = {}
        self._stop = False
        self._lock = threading.Lock()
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
                self.latest[kind] = msg
                self.history.setdefault(kind, []).append((time.monotonic(), msg))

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
    sitl: Sitl
    connect: str
    listener: Listener
    record: Path
    log_dir: Path
    tlog: Path | None
    extra: list = field(default_factory=list)

    def truth(self) -> list[dict[str, float]]:
        """Stop the SITL (flushes the record) and return the true trajectory."""
        self.sitl.stop()
        with open(self.record, newline="") as f:
            return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]


@pytest.fixture
def vehicle(tmp_path):
    """A SITL on free ports (Hummingbird, speed 10), a listener on an extra GCS port, a record."""
    listen_port = free_udp_port()
    listener = Listener(listen_port)
    record = tmp_path / "truth.csv"
    log_dir = tmp_path / "logs"
    # the estimator, the default: true positions are asserted with near_truth (the
    # estimate's own error added); the ground tools' reports of where the vehicle is
    # (LOCAL_POSITION_NED) are the estimate, to the controller's tolerances
    options = SitlOptions(airframe="hummingbird", speed=SPEED, log_dir=log_dir, record=record,
                          gcs=[f"127.0.0.1:{listen_port}"], hil_port=0, gcs_port=free_udp_port(),
                          api_port=free_udp_port(), gcs_local_port=0, api_local_port=0,
                          state_source="estimator")
    sitl = Sitl(options)
    try:
        ep = sitl.start()
        yield Vehicle(sitl, ep.api_url, listener, record, log_dir, ep.tlog)
    finally:
        sitl.stop()
        listener.close()


def near_truth(row: dict[str, float], ned: tuple[float, float, float], tol_m: float) -> bool:
    """A true position (a record row) within ``tol_m`` of ``ned`` (m), the estimate's own
    error (``ESTIMATE_H_M`` horizontally, ``ESTIMATE_V_M`` vertically) added: the vehicle
    flies its estimate, so the truth is off the setpoint by as much as the estimate is."""
    return (math.hypot(row["north"] - ned[0], row["east"] - ned[1]) < tol_m + ESTIMATE_H_M
            and abs(row["down"] - ned[2]) < tol_m + ESTIMATE_V_M)


def local_ned(listener: Listener) -> tuple[float, float, float]:
    m = listener.get("LOCAL_POSITION_NED")
    return m.x, m.y, m.z
