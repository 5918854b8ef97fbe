"""`sectorpilot sitl --fail ... --param ...`: the launcher hands them to the simulator."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from mavkit.geo import EARTH_RADIUS_M, PX4_SITL_HOME

from .conftest import recv
from .test_lockstep import connect


def test_fail_and_param_reach_the_simulator(start_sitl):
    """GPS WRONG (50 m north) and SIM_GPS_USED=7: the vehicle's GPS_RAW_INT, copied from the
    simulator's HIL_GPS, shows both."""
    # ideal sensors: the receiver's own error and latency would hide the exact 50 m
    sitl, ep = start_sitl(fail=["gps:0:wrong"], sim_params=["SIM_GPS_USED=7"], sensors="ideal")
    conn = connect(ep.gcs_remote[1])
    try:
        gps = recv(conn, "GPS_RAW_INT", condition=lambda m: m.lat != 0)
    finally:
        conn.close()
    assert (gps.fix_type, gps.satellites_visible) == (3, 7)
    north_m = math.radians(gps.lat * 1e-7 - PX4_SITL_HOME[0]) * EARTH_RADIUS_M
    assert north_m == pytest.approx(50.0, abs=0.05)


@pytest.mark.parametrize("args", [("--fail", "motor:9:off"), ("--fail", "rc_signal:0:off"),
                                  ("--param", "SIM_BAT_DRAIN=0"), ("--param", "SIM_GPS_USED")])
def test_bad_fail_and_param_exit_2_with_one_line(args):
    proc = subprocess.run([sys.executable, "-m", "gcs_tools", "sitl", *args], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and args[0] in proc.stderr, proc.stderr
