"""`sectorpilot status`: the same numbers as an independent pymavlink listener sees."""

from __future__ import annotations

import json
import math
import time

import pytest

from gcs_tools.launcher import free_udp_port

from .ground import HOME, assert_one_line_error, from_home, sectorpilot, vehicle  # noqa: F401

LOOPS = ("angular_momentum", "attitude", "velocity", "position")


def test_status_json_matches_the_telemetry(vehicle):  # noqa: F811
    c = ("--connect", vehicle.connect)
    L = vehicle.listener
    p = sectorpilot("status", "--json", *c)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["system_id"] == L.get("HEARTBEAT").get_srcSystem() == 1
    assert s["autopilot"] == "PX4" and L.get("HEARTBEAT").autopilot == 12
    assert s["armed"] is False and s["landed_state"] == "ON_GROUND"
    assert list(s["sector"]) == list(LOOPS)                 # the dialect is seen on the ground too
    assert {r["status"] for r in s["sector"].values()} == {"idle"}
    assert s["home"]["lat_deg"] == pytest.approx(HOME[0], abs=1e-7)

    assert sectorpilot("fly", "takeoff", "--alt", "3", *c).returncode == 0
    assert sectorpilot("fly", "goto", "2", "1", "-3", "--yaw", "45", *c).returncode == 0
    asked = time.monotonic()
    p = sectorpilot("status", "--json", *c)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)

    hb = L.get("HEARTBEAT")
    assert s["armed"] is True and hb.base_mode & 128
    assert s["flight_mode"] == "Hold" and hb.custom_mode == 0x03040000
    assert s["landed_state"] == "IN_AIR" and L.get("EXTENDED_SYS_STATE").landed_state == 2
    # the position is one the vehicle sent while the status command ran (the listener got the
    # same frames), to the precision of the wire's fields
    pn, pg = s["position_ned"], s["global"]
    assert L.seen("LOCAL_POSITION_NED", lambda m: math.dist(
        (pn["north_m"], pn["east_m"], pn["down_m"]), (m.x, m.y, m.z)) < 1e-4, since=asked), pn
    assert L.seen("GLOBAL_POSITION_INT", lambda m: (
        pg["lat_deg"] == pytest.approx(m.lat / 1e7, abs=1e-9) and pg["lon_deg"] == pytest.approx(m.lon / 1e7, abs=1e-9)
        and pg["alt_amsl_m"] == pytest.approx(m.alt / 1e3, abs=1e-4)
        and pg["alt_rel_m"] == pytest.approx(m.relative_alt / 1e3, abs=1e-4)), since=asked), pg
    assert math.dist(from_home(L), (2.0, 1.0, -3.0)) < 0.5          # holding the goto's point
    assert s["attitude_deg"]["yaw"] == pytest.approx(math.degrees(L.get("ATTITUDE").yaw), abs=1.0)
    bat = L.get("BATTERY_STATUS")           # the simulator's battery; MAVLink's unknowns without one
    if bat.battery_remaining == -1:
        assert s["battery"] == {"voltage_v": None, "remaining_percent": None}
    else:                                   # (it drains: one the vehicle sent while status ran,
        b = s["battery"]                    # in BATTERY_STATUS or SYS_STATUS, MAVSDK reads both)
        assert any(L.seen(kind, lambda m: b["remaining_percent"] == pytest.approx(
            m.battery_remaining, abs=1.5), since=asked) for kind in ("BATTERY_STATUS", "SYS_STATUS")), b
        assert L.seen("SYS_STATUS", lambda m: b["voltage_v"] == pytest.approx(
            m.voltage_battery / 1000, abs=0.05), since=asked), b
    assert s["failsafe"]["action"] == "none" and s["failures"] == []

    assert list(s["sector"]) == list(LOOPS)
    for i, name in enumerate(LOOPS):
        mine, theirs = s["sector"][name], L.get(f"SECTOR_STABILITY_STATUS[{i}]")
        assert mine["k"] == pytest.approx(theirs.k, rel=1e-6)
        assert mine["status"] == ("insufficient_excitation", "satisfied", "violated")[theirs.status]
        # a drifts in flight (faster on the estimate's noise): one the vehicle sent while the
        # status command ran
        assert L.seen(f"SECTOR_STABILITY_STATUS[{i}]",
                      lambda m: mine["a"] == pytest.approx(m.a, rel=0.05, abs=1e-3), since=asked), mine

    human = sectorpilot("status", *c)
    assert human.returncode == 0 and "Hold, armed, IN_AIR" in human.stdout
    assert "failsafe     none" in human.stdout and "failures     none injected" in human.stdout
    for name in LOOPS:
        assert name in human.stdout


def test_status_unreachable_vehicle_one_line_exit_2():
    port = free_udp_port()
    p = sectorpilot("status", "--connect", f"udpin://127.0.0.1:{port}", "--timeout", "1.5", timeout=30)
    assert_one_line_error(p, status=2, contains="no vehicle answered")


def test_status_help():
    p = sectorpilot("status", "--help")
    assert p.returncode == 0 and "--connect" in p.stdout and "--json" in p.stdout


def test_status_and_fly_show_an_active_failsafe_and_the_injected_failures(vehicle):  # noqa: F811
    """A ground station (pymavlink, GCS heartbeats) goes quiet: the Return failsafe (NAV_DLL_ACT 2)
    stays in force, cleared only by a mode change, which the user's Hold is (a takeover while
    the link stays lost); an injected failure is listed. Both tools say so. (The tools' MAVSDK
    sends its first heartbeat after a wall second: at --speed 10 they are done before.)"""
    from autopilot.mavlink.dialect import mavlink as sp
    from autopilot.mavlink.param_protocol import int32_to_float
    from tests.clients.common import Heartbeats

    c = ("--connect", vehicle.connect)
    L = vehicle.listener
    beats = Heartbeats(L.conn)
    for name, value in (("NAV_DLL_ACT", 2), ("COM_DL_LOSS_T", 5), ("SYS_FAILURE_EN", 1)):
        L.conn.mav.param_set_send(1, 1, name.encode(), int32_to_float(value), sp.MAV_PARAM_TYPE_INT32)
    # the Return from above home must not end before the tools look: hover at home, never land
    # (RTL_LAND_DELAY -1; a Return at home starts descending at once, and under load the tools
    # took long enough for it to land and disarm, which ends the failsafe)
    L.conn.mav.param_set_send(1, 1, b"RTL_LAND_DELAY", -1.0, sp.MAV_PARAM_TYPE_REAL32)
    deadline = time.monotonic() + 10
    while not L.seen("PARAM_VALUE", lambda m: m.param_id == "SYS_FAILURE_EN"):
        assert time.monotonic() < deadline, "no SYS_FAILURE_EN echo"
        time.sleep(0.05)
    L.conn.mav.command_long_send(1, 1, sp.MAV_CMD_INJECT_FAILURE, 0, sp.FAILURE_UNIT_SENSOR_MAG,
                                 sp.FAILURE_TYPE_OFF, 1, 0, 0, 0, 0)    # the state source needs no mag
    p = sectorpilot("fly", "takeoff", "--alt", "3", *c)
    assert p.returncode == 0, p.stderr
    assert "failures: mag 1 off" in p.stderr
    beats.stop()
    deadline = time.monotonic() + 30                 # COM_DL_LOSS_T 5 s + COM_FAIL_ACT_T 5 s
    while not L.seen("FAILSAFE_STATUS", lambda m: m.action == sp.FAILSAFE_ACTION_RTL):
        assert time.monotonic() < deadline, f"no Return failsafe: {L.get('FAILSAFE_STATUS')}"
        time.sleep(0.2)
    p = sectorpilot("status", "--json", *c)
    assert p.returncode == 0, p.stderr
    s = json.loads(p.stdout)
    assert s["flight_mode"] == "Return" and s["failures"] == ["mag 1 off"]
    assert s["failsafe"]["action"] == "rtl" and s["failsafe"]["cause"] == "gcs_connection_loss"
    assert s["failsafe"]["user_mode"] == "Hold"      # (the tools' own heartbeats may bring the link back)
    human = sectorpilot("status", *c)
    assert "failsafe     rtl (gcs connection loss)" in human.stdout and "user mode Hold" in human.stdout
    assert "failures     mag 1 off" in human.stdout
    p = sectorpilot("fly", "hold", *c)               # a mode change ends it, or takes over if still lost
    assert p.returncode == 0, p.stderr
    assert ("failsafe: warning (gcs connection loss), taken over by the user" in p.stderr
            or "failsafe: none" in p.stderr), p.stderr
    assert L.get("HEARTBEAT").custom_mode == 0x03040000
