"""Reset without restart (MAV_CMD_SECTORPILOT_RESET, docs/sitl.md *Reset*), end to end: a
pymavlink ground station on the two SITL processes; the simulator's true trajectory (``record``)
says where the vehicle really went."""

from __future__ import annotations

import csv
import math
import subprocess

from pymavlink import mavutil

from gcs_tools.reset_cmd import reset_vehicle
from mavkit.reset import MAV_CMD_SECTORPILOT_RESET
from tests.clients.common import CLIENT_SPEED, M, command, wait_until
from tests.gcs.ground import SECTORPILOT

from .conftest import free_udp_port

HOLD = 4 << 16 | 3 << 24                # PX4 AUTO_LOITER, packed custom_mode
KILL = 21196


def from_autopilot(m) -> bool:
    return m.get_srcSystem() == 1 and m.get_srcComponent() == 1


def statustext(conn, prefix: str, timeout_s: float = 10.0) -> str:
    return wait_until(conn, "STATUSTEXT", lambda m: m.text.startswith(prefix), timeout_s, prefix).text


def take_off(conn, alt_m: float = 3.0) -> None:
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    ack = command(conn, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt_m)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "GLOBAL_POSITION_INT", lambda m: m.relative_alt > 1000 * (alt_m - 0.5), 60,
               f"takeoff to {alt_m} m")


def test_reset_is_refused_armed_then_puts_the_vehicle_back_on_the_ground_ready_to_fly_with_time_going_on(
        start_sitl, tmp_path):
    record = tmp_path / "truth.csv"
    extra = free_udp_port()
    # ground truth: the reset pose is checked to the centimetre in the vehicle's own telemetry
    # (on the estimator the estimate aligns again from the fixes at the new pose; the shared
    # client vehicles run on it, reset between tests)
    sitl, ep = start_sitl(speed=CLIENT_SPEED, record=record, gcs=[f"127.0.0.1:{extra}"],
                          state_source="ground-truth")
    conn = mavutil.mavlink_connection(ep.gcs_url, source_system=255)
    conn.wait_heartbeat(timeout=20)
    conn.target_system, conn.target_component = 1, 1

    # armed (on the ground, then flying): DENIED, with the reason
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    assert command(conn, MAV_CMD_SECTORPILOT_RESET).result == M.MAV_RESULT_DENIED
    assert statustext(conn, "Reset") == "Reset denied: armed (disarm first)"
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 0).result == M.MAV_RESULT_ACCEPTED
    take_off(conn)
    assert command(conn, MAV_CMD_SECTORPILOT_RESET, 5.0, -3.0, 0.0, 90.0).result == M.MAV_RESULT_DENIED
    # off the ground: DENIED
    assert command(conn, MAV_CMD_SECTORPILOT_RESET, 0.0, 0.0, -3.0).result == M.MAV_RESULT_DENIED
    assert statustext(conn, "Reset").startswith("Reset denied: down -3 m")

    # killed in the air, it falls; reset at (5, -3) heading east
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, KILL).result == M.MAV_RESULT_ACCEPTED
    before = wait_until(conn, "ATTITUDE", from_autopilot, 5, "attitude").time_boot_ms
    assert command(conn, MAV_CMD_SECTORPILOT_RESET, 5.0, -3.0, 0.0, 90.0).result == M.MAV_RESULT_IN_PROGRESS
    final = wait_until(conn, "COMMAND_ACK", lambda m: m.command == MAV_CMD_SECTORPILOT_RESET, 10, "final ack")
    assert final.result == M.MAV_RESULT_ACCEPTED
    assert statustext(conn, "Reset") == "Reset: at rest at north 5 m, east -3 m, yaw 90 deg"
    pos = wait_until(conn, "LOCAL_POSITION_NED", from_autopilot, 5, "position")
    assert math.hypot(pos.x - 5.0, pos.y + 3.0) < 0.01 and abs(pos.z) < 0.01
    assert math.hypot(pos.vx, pos.vy, pos.vz) < 0.01
    att = wait_until(conn, "ATTITUDE", from_autopilot, 5, "attitude")
    assert abs(math.degrees(att.yaw) - 90.0) < 0.5
    assert att.time_boot_ms > before                               # time went on
    hb = wait_until(conn, "HEARTBEAT", from_autopilot, 5, "heartbeat")
    assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and hb.custom_mode == HOLD
    state = wait_until(conn, "EXTENDED_SYS_STATE", from_autopilot, 5, "landed state")
    assert state.landed_state == M.MAV_LANDED_STATE_ON_GROUND
    wait_until(conn, "SYS_STATUS", lambda m: m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK,
               5, "pre-arm checks pass")

    # ready to fly: it takes off from the reset pose; the tool resets it again, back home
    take_off(conn)
    assert command(conn, M.MAV_CMD_NAV_LAND).result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "HEARTBEAT", lambda m: from_autopilot(m) and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED,
               60, "auto-disarm after landing")
    tool = subprocess.run([SECTORPILOT, "reset", "--connect", f"udpin:127.0.0.1:{extra}", "--yaw", "-45"],
                          capture_output=True, text=True, timeout=60)
    assert tool.returncode == 0, tool.stderr + tool.stdout
    assert "reset at north 0 m, east 0 m, yaw -45 deg" in tool.stdout
    att = wait_until(conn, "ATTITUDE", from_autopilot, 5, "attitude")
    times = [att.time_boot_ms]
    reset_vehicle(conn, 1, 1.0, 1.0, 0.0)                          # the fixture's call
    times.append(wait_until(conn, "ATTITUDE", from_autopilot, 5, "attitude").time_boot_ms)
    assert times == sorted(times)
    sitl.stop()

    with open(record) as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f)]
    t = [r["t"] for r in rows]
    assert t == sorted(t) and len(set(t)) == len(t)               # the simulator's clock too
    at_5 = [r for r in rows if math.hypot(r["north"] - 5.0, r["east"] + 3.0) < 0.05]
    assert at_5 and max(-r["down"] for r in at_5) > 2.4            # flew up from the reset pose
    last = rows[-1]
    assert math.hypot(last["north"] - 1.0, last["east"] - 1.0) < 1e-6 and last["landed"] == 1.0
