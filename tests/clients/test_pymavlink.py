"""A plain pymavlink (mavutil) script flies the vehicle: arm, takeoff, offboard, land."""

from __future__ import annotations

import math
import time

import numpy as np
from pymavlink import mavutil

from .common import ESTIMATE_SPREAD_V_M, SHARED_SPEED, M, angle_error, command, wait_until

POSITION_YAW = 0b100111111000           # type_mask: x, y, z and yaw used
TARGET = np.array([3.0, -2.0, -4.0])    # NED, m
TARGET_YAW = math.radians(60.0)


def setpoint(conn, target, yaw):
    conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, POSITION_YAW,
                                                *target, 0, 0, 0, 0, 0, 0, yaw, 0)


def test_pymavlink_script_arms_takes_off_flies_offboard_and_lands(shared_sitl):
    ep = shared_sitl(speed=SHARED_SPEED).endpoints
    conn = mavutil.mavlink_connection(ep.gcs_url, source_system=255)
    hb = conn.wait_heartbeat(timeout=20)
    assert hb is not None and conn.target_system == 1
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.type == M.MAV_TYPE_QUADROTOR
    conn.target_component = 0                   # pymavlink's default: component 0

    # arm, as a script does (arducopter_arm: p1 = 1) and wait for the heartbeat to say so
    conn.arducopter_arm()
    ack = wait_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM, 10, "arm ack")
    assert ack.result == M.MAV_RESULT_ACCEPTED
    assert conn.motors_armed_wait() is None and conn.motors_armed()

    ack = command(conn, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 3.0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "GLOBAL_POSITION_INT", lambda m: m.relative_alt > 2700, 30, "takeoff to 3 m")

    # offboard: stream a setpoint (the current position), then DO_SET_MODE 1 6 0
    here = wait_until(conn, "LOCAL_POSITION_NED", lambda m: True, 5, "position")
    setpoint(conn, (here.x, here.y, here.z), 0.0)
    ack = command(conn, M.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    hb = wait_until(conn, "HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == 6 << 16,
                    5, "OFFBOARD in the heartbeat")
    assert conn.flightmode == "OFFBOARD"

    deadline = time.monotonic() + 60
    reached = None
    while time.monotonic() < deadline:
        setpoint(conn, TARGET, TARGET_YAW)
        pos = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.5)
        att = conn.messages.get("ATTITUDE")
        if pos is None or att is None:
            continue
        err = np.linalg.norm(np.array([pos.x, pos.y, pos.z]) - TARGET)
        if err < 0.2 and angle_error(att.yaw, TARGET_YAW) < math.radians(3) and math.hypot(pos.vx, pos.vy) < 0.2:
            reached = (pos, att)
            break
    assert reached is not None, f"never reached {TARGET} yaw 60 deg: last {pos} {att}"

    ack = command(conn, M.MAV_CMD_NAV_LAND, 0, 0, 0, math.nan, math.nan, math.nan, math.nan)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "HEARTBEAT", lambda m: m.get_srcComponent() == 1 and m.custom_mode == 0x06040000,
               5, "LAND in the heartbeat")
    # touchdown and auto-disarm (COM_DISARM_LAND)
    wait_until(conn, "HEARTBEAT",
               lambda m: m.get_srcComponent() == 1 and not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED,
               60, "auto-disarm after landing")
    state = wait_until(conn, "EXTENDED_SYS_STATE", lambda m: True, 5, "landed state")
    assert state.landed_state == M.MAV_LANDED_STATE_ON_GROUND
    pos = wait_until(conn, "GLOBAL_POSITION_INT", lambda m: True, 5, "position")
    # the estimate's height on the ground over home (the ground estimated at arming): the
    # receiver's change of vertical error since then
    assert abs(pos.relative_alt) < 300 + 1000 * ESTIMATE_SPREAD_V_M
    # it landed where it was (within a metre of the offboard target's horizontal position)
    local = wait_until(conn, "LOCAL_POSITION_NED", lambda m: True, 5, "position")
    assert math.hypot(local.x - TARGET[0], local.y - TARGET[1]) < 1.0
