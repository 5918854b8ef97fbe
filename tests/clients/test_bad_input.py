"""Malformed, truncated and out-of-range input from a ground station: refused or ignored,
never fatal. After each batch the autopilot still runs, still holds its altitude in the air,
and its output has no traceback."""

from __future__ import annotations

import math
import random
import socket
import struct
import time

import pytest
from pymavlink import mavutil

from gcs_tools.launcher import Sitl

from .common import CLIENT_SPEED, M, command, listen, wait_until
from .conftest import sitl_options

HOLD = 0x03040000
HOVER_ALT_M = 5.0
POSITION_YAW = 0b100111111000
VELOCITY_ONLY = 0b110111000111


@pytest.fixture(scope="module")
def flying():
    """One vehicle for the module: armed, hovering at 5 m in Hold."""
    import os
    saved = os.environ.get("MAVLINK20")
    os.environ["MAVLINK20"] = "1"
    mavutil.set_dialect("all")
    sitl = Sitl(sitl_options(speed=CLIENT_SPEED))
    ep = sitl.start()
    try:
        conn = listen(ep.gcs_remote[1], source_component=190)
        raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
        ack = command(conn, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, HOVER_ALT_M)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        wait_until(conn, "GLOBAL_POSITION_INT", lambda m: abs(m.relative_alt / 1000 - HOVER_ALT_M) < 0.1,
                   30, "takeoff")
        wait_until(conn, "HEARTBEAT", lambda m: m.custom_mode == HOLD, 10, "Hold after takeoff")
        settle(conn)
        yield sitl, ep, conn, raw
    finally:
        sitl.stop()
        if saved is None:
            os.environ.pop("MAVLINK20", None)
        else:
            os.environ["MAVLINK20"] = saved


def settle(conn, timeout_s: float = 30.0) -> None:
    """Wait until the hover is steady: 1 s of wall time within 0.1 m of 5 m, slow."""
    deadline = time.monotonic() + timeout_s
    since = None
    while time.monotonic() < deadline:
        m = conn.recv_match(type="GLOBAL_POSITION_INT", blocking=True, timeout=0.5)
        if m is None:
            continue
        if abs(m.relative_alt / 1000 - HOVER_ALT_M) < 0.1 and abs(m.vz) < 10:
            since = since or time.monotonic()
            if time.monotonic() - since > 1.0:
                return
        else:
            since = None
    raise AssertionError(f"the hover never settled: {m}")


def drain(conn) -> None:
    while conn.recv_match(blocking=False) is not None:
        pass


def assert_still_flying(sitl, conn, seconds: float = 1.0) -> None:
    """Alive, armed, in Hold at its altitude for ``seconds`` of wall time, no traceback."""
    drain(conn)
    deadline = time.monotonic() + seconds
    n = 0
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["GLOBAL_POSITION_INT", "HEARTBEAT"], blocking=True, timeout=0.5)
        if m is None or m.get_srcComponent() != 1:
            continue
        if m.get_type() == "HEARTBEAT":
            assert m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED and m.custom_mode == HOLD, m
        else:
            n += 1
            assert abs(m.relative_alt / 1000 - HOVER_ALT_M) < 0.3, m
            assert math.hypot(m.vx, m.vy) < 30 and abs(m.vz) < 30, m      # cm/s
    assert n > 0, "no position telemetry"
    assert sitl.poll() is None, sitl.poll()
    assert not any("Traceback" in line or "Error" in line for line in sitl.autopilot.tail), sitl.autopilot.tail


def frame(msg, seq: int = 0) -> bytes:
    packer = M.MAVLink(None, srcSystem=255, srcComponent=190)
    packer.seq = seq
    return msg.pack(packer)


def test_malformed_frames_and_garbage_are_dropped(flying):
    sitl, ep, conn, raw = flying
    rng = random.Random(7)
    good = frame(M.MAVLink_command_long_message(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0,
                                                M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0))
    bad_crc = good[:-2] + bytes([good[-2] ^ 0xFF, good[-1] ^ 0x55])
    unknown = bytearray(frame(M.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)))
    unknown[7:10] = (0xABCDE).to_bytes(3, "little")             # msgid nobody knows
    long_len = bytearray(good)
    long_len[1] = 255                                           # claims 255 payload bytes
    signed_flag = bytearray(good)
    signed_flag[2] |= 0x01                                      # "signed", no signature
    v1 = bytes([0xFE, 9, 0, 255, 190, 0]) + bytes(9) + b"\x00\x00"   # MAVLink 1, bad CRC
    datagrams = [b"", b"\x00", b"\xfd", good[:5], good[:len(good) // 2], good[:-1], bad_crc,
                 bytes(unknown), bytes(long_len), bytes(signed_flag), v1, b"\xfd" * 300, b"\xfe" * 300,
                 bytes(rng.getrandbits(8) for _ in range(2000)), good[6:], bad_crc * 20,
                 b"\xfd\x09" + bytes(rng.getrandbits(8) for _ in range(40))]
    datagrams += [bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 280))) for _ in range(200)]
    datagrams += [b"\xfd" + bytes(rng.getrandbits(8) for _ in range(rng.randint(9, 280))) for _ in range(200)]
    # in batches (a burst of hundreds would only overflow the socket's receive buffer), each
    # followed by a good frame: the link parses it right after the garbage
    for i in range(0, len(datagrams), 20):
        for d in datagrams[i:i + 20]:
            raw.sendto(d, ep.gcs_local)
        drain(conn)
        raw.sendto(good, ep.gcs_local)
        wait_until(conn, "AUTOPILOT_VERSION", lambda m: True, 5,
                   f"an answer to a good frame after garbage datagrams {i}..{i + 19}")
    assert_still_flying(sitl, conn)


@pytest.mark.parametrize("cmd, params, result", [
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (math.nan,), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (5,), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_COMPONENT_ARM_DISARM, (math.inf, 21196), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_SET_MESSAGE_INTERVAL, (math.nan, 1e5), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_SET_MESSAGE_INTERVAL, (M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, math.nan), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_REPOSITION, (-1, 1, 0, math.nan, 1000, 8.5, 490), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_REPOSITION, (-1, 1, 0, math.nan, 47.4, 1000, 490), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_REPOSITION, (-1, 1, 0, math.nan, math.nan, math.nan, math.inf), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_REPOSITION, (-1, 1, 0, math.inf, math.nan, math.nan, math.nan), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_MODE, (1, 99, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_MODE, (1, 4, 77), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_MODE, (1, math.nan, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_MODE, (1, math.inf, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_MODE, (1, -5, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_SET_STANDARD_MODE, (math.inf,), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_CONDITION_YAW, (math.nan, 0, 0, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_DO_CHANGE_SPEED, (1, math.inf, -1, 0), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, math.nan, math.nan, math.nan, math.inf), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_REQUEST_MESSAGE, (math.nan,), M.MAV_RESULT_DENIED),
    (M.MAV_CMD_REQUEST_MESSAGE, (1e30,), M.MAV_RESULT_UNSUPPORTED),
    (M.MAV_CMD_DO_SET_MISSION_CURRENT, (math.inf,), M.MAV_RESULT_DENIED),
    (31999, (), M.MAV_RESULT_UNSUPPORTED),
    (M.MAV_CMD_DO_SET_HOME, (0, 0, 0, 0, math.nan, 8.5, 488), M.MAV_RESULT_DENIED),
])
def test_bad_command_parameters_are_refused(flying, cmd, params, result):
    sitl, ep, conn, raw = flying
    drain(conn)
    ack = command(conn, cmd, *params, timeout_s=5)
    assert ack.result == result, (ack, params)
    if result == M.MAV_RESULT_DENIED:                    # every denial says why (docs/vehicle.md)
        wait_until(conn, "STATUSTEXT", lambda m: m.severity <= M.MAV_SEVERITY_WARNING, 3,
                   f"the reason command {cmd} {params} was denied")
    assert_still_flying(sitl, conn, 0.5)


def test_bad_command_int_is_refused(flying):
    sitl, ep, conn, raw = flying
    for frame_, x, y, z, result in [(3, 2_000_000_000, 85_455_940, 5.0, M.MAV_RESULT_DENIED),
                                    (3, 473_977_420, 2_000_000_000, 5.0, M.MAV_RESULT_DENIED),
                                    (3, 0, 0, math.inf, M.MAV_RESULT_DENIED),
                                    (1, 0, 0, 5.0, M.MAV_RESULT_UNSUPPORTED)]:     # local frame
        conn.mav.command_int_send(1, 1, frame_, M.MAV_CMD_DO_REPOSITION, 0, 0, -1, 1, 0, math.nan, x, y, z)
        ack = wait_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_DO_REPOSITION, 5, "ack")
        assert ack.result == result, (frame_, x, y, z, ack)
    assert_still_flying(sitl, conn)


def test_non_finite_setpoints_are_ignored(flying):
    sitl, ep, conn, raw = flying
    for bad in (math.nan, math.inf, -math.inf):
        for _ in range(5):
            conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, POSITION_YAW,
                                                        bad, 0, -5, 0, 0, 0, 0, 0, 0, 0, 0)
            conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, VELOCITY_ONLY,
                                                        0, 0, 0, bad, 0, bad, 0, 0, 0, 0, 0)
            conn.mav.set_position_target_global_int_send(0, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT,
                                                         POSITION_YAW, 473_977_420, 85_455_940, bad,
                                                         0, 0, 0, 0, 0, 0, 0, 0)
    # and switching to OFFBOARD on the strength of them is refused: no fresh valid setpoint
    # (a non-finite yaw alone is "no yaw" and leaves a valid setpoint: not sent here)
    ack = command(conn, M.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert ack.result == M.MAV_RESULT_DENIED
    assert_still_flying(sitl, conn, 1.5)


def test_non_finite_attitude_setpoints_are_ignored(flying):
    sitl, ep, conn, raw = flying
    nan = math.nan
    for q, rates, thrust, mask in [((nan, 0, 0, 0), (0, 0, 0), 0.5, 0b111),     # attitude
                                   ((0, 0, 0, 0), (0, 0, 0), 0.5, 0b111),       # no rotation at all
                                   ((1, 0, 0, 0), (0, 0, 0), nan, 0b111),       # thrust
                                   ((1, 0, 0, 0), (nan, 0, math.inf), 0.5, 128),   # body rates
                                   ((1, 0, 0, 0), (0, 0, 0), 0.5, 128 | 0b11)]:    # neither
        for _ in range(3):
            conn.mav.set_attitude_target_send(0, 1, 1, mask, q, *rates, thrust)
    ack = command(conn, M.MAV_CMD_DO_SET_MODE, 1, 6, 0)
    assert ack.result == M.MAV_RESULT_DENIED
    assert_still_flying(sitl, conn, 1.5)


def test_offboard_ignores_non_finite_setpoints_between_good_ones(flying):
    sitl, ep, conn, raw = flying
    here = wait_until(conn, "LOCAL_POSITION_NED", lambda m: True, 5, "position")
    target = (here.x, here.y, here.z)

    def good():
        conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, POSITION_YAW,
                                                    *target, 0, 0, 0, 0, 0, 0, 0, 0)
    good()
    assert command(conn, M.MAV_CMD_DO_SET_MODE, 1, 6, 0).result == M.MAV_RESULT_ACCEPTED
    deadline = time.monotonic() + 1.5
    while time.monotonic() < deadline:
        good()
        conn.mav.set_position_target_local_ned_send(0, 1, 1, M.MAV_FRAME_LOCAL_NED, POSITION_YAW,
                                                    math.nan, math.inf, -math.inf, 0, 0, 0, 0, 0, 0, math.nan, 0)
        m = conn.recv_match(type="LOCAL_POSITION_NED", blocking=True, timeout=0.05)
        if m is not None:
            assert all(math.isfinite(v) for v in (m.x, m.y, m.z))
            assert math.dist((m.x, m.y, m.z), target) < 0.3, m
    # back to Hold (stop streaming would do it too: offboard loss)
    assert command(conn, M.MAV_CMD_DO_SET_MODE, 1, 4, 3).result == M.MAV_RESULT_ACCEPTED
    assert_still_flying(sitl, conn)


def upload(conn, items, count=None):
    """MISSION_COUNT, then answer each MISSION_REQUEST_INT from ``items`` (a function of seq);
    returns the MISSION_ACK."""
    n = count if count is not None else len(items)
    conn.mav.mission_count_send(1, 1, n, 0)
    deadline = time.monotonic() + 10
    while time.monotonic() < deadline:
        m = conn.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True,
                            timeout=0.5)
        if m is None or m.get_srcComponent() != 1:
            continue
        if m.get_type() == "MISSION_ACK":
            return m
        assert m.get_type() == "MISSION_REQUEST_INT"
        items(m.seq)
    raise AssertionError("no MISSION_ACK")


def wp(conn, seq, frame_=3, cmd=16, x=473_977_420, y=85_455_940, z=5.0):
    conn.mav.mission_item_int_send(1, 1, seq, frame_, cmd, 0, 1, 0, 0, 0, 0, x, y, z, 0)


@pytest.mark.parametrize("bad, result", [
    (dict(z=math.nan), M.MAV_MISSION_INVALID_PARAM7),
    (dict(z=math.inf), M.MAV_MISSION_INVALID_PARAM7),
    (dict(x=2_000_000_000), M.MAV_MISSION_INVALID_PARAM5_X),
    (dict(cmd=31999), M.MAV_MISSION_UNSUPPORTED),
    (dict(frame_=77), M.MAV_MISSION_UNSUPPORTED_FRAME),
])
def test_bad_mission_items_end_the_upload_with_an_error(flying, bad, result):
    sitl, ep, conn, raw = flying
    ack = upload(conn, lambda seq: wp(conn, seq, **(bad if seq == 1 else {})), count=3)
    assert ack.type == result, ack
    assert ack.target_system == 255 and ack.target_component == 190
    assert_still_flying(sitl, conn, 0.5)


def test_bad_legacy_mission_item_coordinates_are_refused(flying):
    sitl, ep, conn, raw = flying

    def item(seq):
        lat = math.nan if seq == 1 else 47.3977
        conn.mav.mission_item_send(1, 1, seq, 3, 16, 0, 1, 0, 0, 0, 0, lat, 8.5456, 5.0, 0)
    ack = upload(conn, item, count=2)
    assert ack.type == M.MAV_MISSION_INVALID_PARAM5_X, ack
    assert_still_flying(sitl, conn, 0.5)


def test_out_of_order_mission_items_are_re_requested(flying):
    sitl, ep, conn, raw = flying
    conn.mav.mission_count_send(1, 1, 2, 0)
    req = wait_until(conn, "MISSION_REQUEST_INT", lambda m: True, 5, "request")
    assert req.seq == 0
    wp(conn, 1)                                             # out of order
    again = wait_until(conn, "MISSION_REQUEST_INT", lambda m: True, 5, "re-request")
    assert again.seq == 0
    wp(conn, 5)
    assert wait_until(conn, "MISSION_REQUEST_INT", lambda m: True, 5, "re-request").seq == 0
    wp(conn, 0)
    assert wait_until(conn, "MISSION_REQUEST_INT", lambda m: True, 5, "next").seq == 1
    wp(conn, 1)
    ack = wait_until(conn, "MISSION_ACK", lambda m: True, 5, "ack")
    assert ack.type == M.MAV_MISSION_ACCEPTED
    # an item with no upload in progress is ignored; a wrong seq again and again ends it
    wp(conn, 7)
    conn.mav.mission_count_send(1, 1, 2, 0)
    wait_until(conn, "MISSION_REQUEST_INT", lambda m: m.seq == 0, 5, "request")
    for _ in range(10):
        wp(conn, 9)
    ack = wait_until(conn, "MISSION_ACK", lambda m: True, 5, "ack")
    assert ack.type == M.MAV_MISSION_INVALID_SEQUENCE
    assert_still_flying(sitl, conn, 0.5)


def param_value(conn, name):
    return wait_until(conn, "PARAM_VALUE", lambda m: m.param_id == name, 3, f"PARAM_VALUE {name}")


@pytest.mark.parametrize("name, value, ptype", [
    ("MPC_XY_CRUISE", 1e9, M.MAV_PARAM_TYPE_REAL32),            # out of range
    ("MPC_XY_CRUISE", math.nan, M.MAV_PARAM_TYPE_REAL32),
    ("MPC_XY_CRUISE", math.inf, M.MAV_PARAM_TYPE_REAL32),
    ("MPC_XY_CRUISE", 4.0, M.MAV_PARAM_TYPE_INT32),             # wrong type
    ("MPC_XY_CRUISE", 4.0, 99),
    ("COM_RC_IN_MODE", 2.0, M.MAV_PARAM_TYPE_REAL32),           # an INT32 sent as REAL32
    ("COM_RC_IN_MODE", struct.unpack("<f", struct.pack("<i", 99))[0], M.MAV_PARAM_TYPE_INT32),
    ("COM_RC_IN_MODE", math.nan, M.MAV_PARAM_TYPE_INT32),
])
def test_bad_param_set_echoes_the_old_value_and_a_statustext(flying, name, value, ptype):
    sitl, ep, conn, raw = flying
    conn.mav.param_request_read_send(1, 1, name.encode(), -1)
    old = param_value(conn, name)
    drain(conn)
    conn.mav.param_set_send(1, 1, name.encode(), value, ptype)
    echo = param_value(conn, name)
    assert echo.param_type == old.param_type
    assert struct.pack("<f", echo.param_value) == struct.pack("<f", old.param_value)
    text = wait_until(conn, "STATUSTEXT", lambda m: m.severity <= M.MAV_SEVERITY_WARNING, 3, "a warning")
    assert text.text
    assert_still_flying(sitl, conn, 0.5)


def test_unknown_param_set_gets_a_statustext(flying):
    sitl, ep, conn, raw = flying
    drain(conn)
    for raw_name in (b"NO_SUCH_PARAM", b"\xff\xfe\x01", b""):
        conn.mav.param_set_send(1, 1, raw_name, 1.0, M.MAV_PARAM_TYPE_REAL32)
        wait_until(conn, "STATUSTEXT", lambda m: "unknown" in m.text.lower(), 3, "unknown parameter")
    conn.mav.param_request_read_send(1, 1, b"NO_SUCH_PARAM", -1)
    conn.mav.param_request_read_send(1, 1, b"", 30000)
    assert conn.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5) is None
    assert_still_flying(sitl, conn)
