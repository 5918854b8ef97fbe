"""MAVLink 2 signing end to end: the SITL with a key, pymavlink's mavutil (``setup_signing``)
as the independent ground station, MAVSDK on the API link that accepts it unsigned."""

from __future__ import annotations

import asyncio
import socket
import time

import pytest
from pymavlink import mavutil
from pymavlink.dialects.v20 import common as C

from autopilot.mavlink.dialect import use_dialect
from autopilot.mavlink.signing import write_key

from .common import CLIENT_SPEED
from .conftest import recv
from .mavsdk_support import native_system, read_record, run

KEY = bytes.fromhex("8f" * 8 + "13" * 8 + "a5" * 8 + "3c" * 8)
OTHER_KEY = bytes(32)[:-1] + b"\x01"
SIGNED_GCS = (255, 190)


@pytest.fixture
def key_file(tmp_path):
    path = tmp_path / "vehicle.key"
    write_key(path, KEY)
    return path


def signed_client(port: int, key: bytes = KEY):
    """mavutil on the GCS port, signing with ``key`` and refusing unsigned frames (no
    callback), the sectorpilot dialect for LINK_SECURITY_STATUS."""
    use_dialect(make_current=False)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="sectorpilot",
                                      source_system=SIGNED_GCS[0], source_component=SIGNED_GCS[1])
    conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=None, link_id=7)
    return conn


def vehicle_timestamp(msg) -> int:
    buf = msg.get_msgbuf()
    return int.from_bytes(bytes(buf[-12:-6]), "little")


def heartbeat(conn, timeout_s: float = 20.0):
    return recv(conn, "HEARTBEAT", timeout_s, lambda m: m.get_srcSystem() == 1 and m.get_srcComponent() == 1)


def no_ack(conn, command: int, wait_s: float = 1.5) -> bool:
    deadline = time.monotonic() + wait_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
        if m is not None and m.command == command:
            return False
    return True


def link_status(conn, name: str = "gcs", condition=lambda m: True, timeout_s: float = 10.0):
    return recv(conn, "LINK_SECURITY_STATUS", timeout_s, lambda m: m.link_name == name and condition(m))


def arm_frame(packer, arm: float = 1.0) -> bytes:
    return C.MAVLink_command_long_message(1, 1, C.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                          arm, 0, 0, 0, 0, 0, 0).pack(packer)


def packer(key: bytes | None, sysid: int = 250):
    m = C.MAVLink(None, srcSystem=sysid, srcComponent=190)
    if key is not None:
        m.signing.secret_key, m.signing.sign_outgoing, m.signing.link_id = key, True, 3
        m.signing.timestamp = int((time.time() - 1420070400) * 1e5)
    return m


def test_require_drops_unsigned_and_badly_signed_commands_and_replays(start_sitl, key_file):
    sitl, ep = start_sitl(speed=CLIENT_SPEED, signing_key=key_file, gcs_signing="require",
                          api_signing="accept")
    conn = signed_client(ep.gcs_remote[1])
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        hb = heartbeat(conn)                    # mavutil refuses unsigned: this one verified
        assert hb.get_signed() and hb.get_link_id() == 0
        assert conn.mav.signing.goodsig_count > 0 and conn.mav.signing.badsig_count == 0

        raw.sendto(arm_frame(packer(None)), ep.gcs_local)                   # unsigned
        assert no_ack(conn, C.MAV_CMD_COMPONENT_ARM_DISARM)
        raw.sendto(arm_frame(packer(OTHER_KEY)), ep.gcs_local)              # another key
        assert no_ack(conn, C.MAV_CMD_COMPONENT_ARM_DISARM)
        assert not heartbeat(conn).base_mode & C.MAV_MODE_FLAG_SAFETY_ARMED
        status = link_status(conn, condition=lambda m: m.unsigned_dropped and m.bad_signature)
        assert (status.unsigned_dropped, status.bad_signature, status.signed_accepted) == (1, 1, 0)
        warning = recv(conn, "STATUSTEXT", 10, lambda m: "rejected" in m.text)
        assert "Link gcs" in warning.text

        signed = packer(KEY)
        frame = arm_frame(signed)
        raw.sendto(frame, ep.gcs_local)                                     # signed: accepted
        ack = recv(conn, "COMMAND_ACK", 10, lambda m: m.command == C.MAV_CMD_COMPONENT_ARM_DISARM)
        assert ack.result == C.MAV_RESULT_ACCEPTED and ack.get_signed()
        assert heartbeat(conn).base_mode & C.MAV_MODE_FLAG_SAFETY_ARMED

        disarm = arm_frame(signed, 0.0)
        raw.sendto(disarm, ep.gcs_local)
        recv(conn, "COMMAND_ACK", 10, lambda m: m.command == C.MAV_CMD_COMPONENT_ARM_DISARM)
        raw.sendto(frame, ep.gcs_local)                                     # the ARM replayed
        assert no_ack(conn, C.MAV_CMD_COMPONENT_ARM_DISARM)
        assert not heartbeat(conn).base_mode & C.MAV_MODE_FLAG_SAFETY_ARMED
        link_status(conn, condition=lambda m: m.replayed == 1 and m.signed_accepted == 2)

        # mavutil's own signed sends work as well (its own stream, link id 7)
        conn.mav.command_long_send(1, 1, C.MAV_CMD_REQUEST_MESSAGE, 0,
                                   C.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
        assert recv(conn, "AUTOPILOT_VERSION", 10).get_signed()
    finally:
        raw.close()
        conn.close()
    assert sitl.poll() is None


def test_a_restart_keeps_timestamps_monotonic_and_still_rejects_old_frames(start_sitl, key_file):
    sitl, ep = start_sitl(speed=CLIENT_SPEED, signing_key=key_file)
    conn = signed_client(ep.gcs_remote[1])
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        heartbeat(conn)
        frame = C.MAVLink_command_long_message(1, 1, C.MAV_CMD_REQUEST_MESSAGE, 0,
                                               C.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0,
                                               0).pack(packer(KEY))
        raw.sendto(frame, ep.gcs_local)
        recv(conn, "AUTOPILOT_VERSION", 10)
        last = max(vehicle_timestamp(heartbeat(conn)) for _ in range(3))
        sitl.stop()
        conn.close()

        sitl, ep = start_sitl(speed=CLIENT_SPEED, signing_key=key_file, gcs_port=ep.gcs_remote[1])
        conn = signed_client(ep.gcs_remote[1])
        first = heartbeat(conn)
        assert vehicle_timestamp(first) > last
        raw.sendto(frame, ep.gcs_local)                 # accepted by the first run: a replay now
        link_status(conn, condition=lambda m: m.replayed == 1)
        assert conn.recv_match(type="AUTOPILOT_VERSION", blocking=True, timeout=1.0) is None
    finally:
        raw.close()
        conn.close()


def test_mavsdk_flies_on_the_api_link_that_accepts_it_unsigned(start_sitl, key_file, tmp_path):
    """The recommended set-up: the GCS link requires signing, the API link (loopback) accepts
    MAVSDK, which cannot sign; its telemetry is signed and MAVSDK reads it all the same."""
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    record = tmp_path / "truth.csv"
    sitl, ep = start_sitl(speed="8", record=record, signing_key=key_file)   # defaults: require, accept
    conn = signed_client(ep.gcs_remote[1])

    async def flow():
        async with native_system(ep.api_url) as system:
            action, telemetry = ActionAsync(system), TelemetryAsync(system)
            await action.arm()
            await action.takeoff()
            await asyncio.sleep(1.5)
            assert await telemetry.in_air()
            assert abs((await telemetry.position()).relative_altitude_m - 2.5) < 0.3
            await action.land()

            async def disarmed():
                async for armed in telemetry.subscribe_armed():
                    if not armed:
                        return
            await asyncio.wait_for(disarmed(), 30)

    try:
        run(flow(), 90)
        api = link_status(conn, "api", lambda m: m.unsigned_accepted > 0)
        assert api.policy == 1 and api.bad_signature == 0     # accept; nothing rejected
        assert heartbeat(conn).get_signed()
    finally:
        conn.close()
    sitl.stop()
    rows = read_record(record)
    assert max(-r["down"] for r in rows) > 2.2 and rows[-1]["landed"] == 1.0
