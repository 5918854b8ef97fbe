"""A real flight log for the ground-tool tests: a short scripted SITL flight at --speed max.

Imported by the test modules that need it (a module, not conftest.py, so that it stays
local to them).
"""

from __future__ import annotations

import time
from pathlib import Path

import pytest

from gcs_tools.launcher import Sitl, SitlOptions, free_udp_port

FLIGHT_CSV = "t,north,east,down,yaw\n0,0,0,-1,0\n1,1,0,-1,0\n3,1,-1,-1.5,45\n5,0,0,-1,0\n8,0,0,-1,0\n"
FLIGHT_END_S = 8.0


def last_time_boot_s(tlog: Path) -> float:
    """Simulation time of the newest LOCAL_POSITION_NED in a (growing) tlog."""
    from pymavlink import mavutil
    conn = mavutil.mavlink_connection(str(tlog), dialect="sectorpilot")
    last = 0.0
    try:
        while (m := conn.recv_match(type="LOCAL_POSITION_NED")) is not None:
            last = m.time_boot_ms * 1e-3
    finally:
        conn.close()
    return last


@pytest.fixture(scope="session")
def flight_log(tmp_path_factory) -> Path:
    """The tlog of the scripted flight above (Hummingbird), once it has reached FLIGHT_END_S."""
    from autopilot.mavlink.dialect import use_dialect
    use_dialect()
    work = tmp_path_factory.mktemp("flight")
    csv = work / "flight.csv"
    csv.write_text(FLIGHT_CSV)
    options = SitlOptions(airframe="hummingbird", speed="max", flight=str(csv), log_dir=work / "logs",
                          hil_port=0, gcs_port=free_udp_port(), api_port=free_udp_port(),
                          gcs_local_port=0, api_local_port=0, pin_cpu="none")
    sitl = Sitl(options)
    try:
        endpoints = sitl.start()
        deadline = time.monotonic() + 60
        while last_time_boot_s(endpoints.tlog) < FLIGHT_END_S + 0.5:
            assert time.monotonic() < deadline, "the scripted flight never reached its end in the log"
            time.sleep(0.3)
    finally:
        sitl.stop()
    return endpoints.tlog
