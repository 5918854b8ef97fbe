"""`sectorpilot fly ...` as a user runs it, checked by an independent pymavlink listener and
the simulator's true trajectory."""

from __future__ import annotations

import math
import time

from mavkit.geo import ned_to_geodetic
from tests.clients.common import ESTIMATE_SPREAD_H_M

from .ground import HOME, assert_one_line_error, from_home, local_ned, near_truth, sectorpilot, vehicle  # noqa: F401

CUSTOM_HOLD = 0x03040000


def test_fly_takeoff_goto_hold_land_arm_disarm_rtl(vehicle):  # noqa: F811
    """Every `fly` subcommand in one flight, as a user chains them: twelve `sectorpilot`
    processes, each connecting MAVSDK afresh (about a wall second each), and a Return from
    30 m at speed 10, which its clients' wall-clock waits allow (about 45 s in all)."""
    c = ("--connect", vehicle.connect)
    L = vehicle.listener

    # on the ground, goto is refused with one line and status 1
    assert_one_line_error(sectorpilot("fly", "goto", "1", "1", "-2", *c), status=1, contains="take off first")

    p = sectorpilot("fly", "takeoff", "--alt", "3", *c)
    assert p.returncode == 0, p.stderr
    assert "taking off to 3.00 m" in p.stderr
    # above where it stood: home and the take-off point are two estimates of one true point
    n, e, d = from_home(L)
    assert abs(-d - 3.0) < 0.35 and math.hypot(n, e) < 0.3 + ESTIMATE_SPREAD_H_M, (n, e, d)
    assert L.get("HEARTBEAT").base_mode & 128

    p = sectorpilot("fly", "goto", "4", "-2", "-5", "--yaw", "90", *c)
    assert p.returncode == 0, p.stderr
    n, e, d = from_home(L)
    assert math.dist((n, e, d), (4, -2, -5)) < 0.5, (n, e, d)
    assert abs(math.degrees(L.get("ATTITUDE").yaw) - 90.0) < 5.0
    assert L.get("HEARTBEAT").custom_mode == CUSTOM_HOLD

    # the same point in geodetic coordinates: alt AMSL
    lat, lon, _ = ned_to_geodetic(1.0, 2.0, 0.0, HOME)
    p = sectorpilot("fly", "goto", "--lat", f"{lat:.8f}", "--lon", f"{lon:.8f}", "--alt", "492", *c)
    assert p.returncode == 0, p.stderr
    g = L.get("GLOBAL_POSITION_INT")
    n, e, d = local_ned(L)
    assert math.dist((n, e, d), (1, 2, -4)) < 0.5, (n, e, d)
    assert abs(g.alt / 1000 - 492.0) < 0.5

    assert sectorpilot("fly", "hold", *c).returncode == 0
    assert L.get("HEARTBEAT").custom_mode == CUSTOM_HOLD

    p = sectorpilot("fly", "land", *c)
    assert p.returncode == 0, p.stderr
    assert "disarmed" in p.stderr
    assert not L.get("HEARTBEAT").base_mode & 128
    assert L.get("EXTENDED_SYS_STATE").landed_state == 1          # ON_GROUND

    # armed on the ground it disarms by itself COM_DISARM_PRFLT (10 s) later: 1 s of wall
    # time at speed 10, so the armed heartbeat is looked for since the command, not now
    before = time.monotonic()
    assert sectorpilot("fly", "arm", *c).returncode == 0
    assert L.seen("HEARTBEAT", lambda m: m.base_mode & 128, since=before)
    assert sectorpilot("fly", "disarm", *c).returncode == 0
    assert not L.get("HEARTBEAT").base_mode & 128

    # rtl from the air: climbs to RTL_RETURN_ALT, comes home, lands, disarms
    assert sectorpilot("fly", "takeoff", *c).returncode == 0
    p = sectorpilot("fly", "rtl", *c)
    assert p.returncode == 0, p.stderr

    rows = vehicle.truth()
    assert max(-r["down"] for r in rows) > 25.0          # RTL_RETURN_ALT 30 m
    assert any(near_truth(r, (4, -2, -5), 0.3, from_home=True) for r in rows)
    last = rows[-1]
    # home is where the estimate put the vehicle at arming: the Return lands off it by the
    # receiver's change of error since then
    assert last["landed"] == 1.0 and math.hypot(last["north"], last["east"]) < 0.5 + ESTIMATE_SPREAD_H_M, last


def test_fly_times_out_with_one_line(vehicle):  # noqa: F811
    c = ("--connect", vehicle.connect)
    p = sectorpilot("fly", "takeoff", "--alt", "50", "--max-wait", "0.5", *c)
    assert p.returncode == 1 and "Traceback" not in p.stderr
    last = p.stderr.strip().splitlines()[-1]           # progress lines, then one line saying why
    assert last == "sectorpilot fly takeoff: timed out after 0.5 s waiting for the takeoff to 50.00 m"


def test_fly_bad_input(vehicle):  # noqa: F811
    c = ("--connect", vehicle.connect)
    assert_one_line_error(sectorpilot("fly", "goto", "1", "2", *c), contains="NORTH EAST DOWN")
    assert_one_line_error(sectorpilot("fly", "goto", "1", "2", "3", "--lat", "47", *c))
    assert_one_line_error(sectorpilot("fly", "takeoff", "--alt", "-3", *c), contains="--alt")
