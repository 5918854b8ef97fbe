"""The .tlog survives a crash: ``kill -9`` the autopilot mid-flight and the log reads back
whole with pymavlink, up to its last flush (every 0.5 s of wall time)."""

from __future__ import annotations

import math
import signal
import struct
import time

from pymavlink import mavutil

from .conftest import recv

SPEED = "10"
FLUSH_S = 0.5


def records(path) -> list[bytes]:
    """The .tlog's frames, each after its 8-byte timestamp; fails on a torn record."""
    data = path.read_bytes()
    frames, i = [], 0
    while i < len(data):
        assert i + 8 + 12 <= len(data), f"torn record at byte {i} of {len(data)}"
        (stamp,) = struct.unpack_from(">Q", data, i)
        start = i + 8
        assert data[start] == 0xFD, f"no MAVLink 2 frame at byte {start}"
        end = start + 12 + data[start + 1] + (13 if data[start + 2] & 1 else 0)
        assert end <= len(data), f"torn frame at byte {start} of {len(data)}"
        frames.append(data[start:end])
        i = end
    return frames


def test_the_tlog_reads_back_whole_after_kill_9_mid_flight(start_sitl, tmp_path):
    sitl, ep = start_sitl(speed=SPEED, log_dir=tmp_path)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{ep.gcs_remote[1]}", source_system=255,
                                      source_component=190)
    try:
        recv(conn, "HEARTBEAT")
        conn.mav.command_long_send(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0)                  # arm
        conn.mav.command_long_send(1, 1, 22, 0, 0, 0, 0, math.nan, math.nan, math.nan, 5.0)
        recv(conn, "GLOBAL_POSITION_INT", 60, lambda m: m.relative_alt > 2000)       # climbing
        time.sleep(1.2)
        seen_ms = recv(conn, "ATTITUDE").time_boot_ms
        sitl.autopilot.proc.send_signal(signal.SIGKILL)
        sitl.autopilot.proc.wait(10)
    finally:
        conn.close()
    frames = records(ep.tlog)
    assert len(frames) > 100

    log = mavutil.mavlink_connection(str(ep.tlog))
    messages = []
    while (m := log.recv_msg()) is not None:
        messages.append(m)
    assert [m.get_type() for m in messages if m.get_type() == "BAD_DATA"] == []
    assert len(messages) == len(frames)
    last_ms = max(m.time_boot_ms for m in messages if m.get_type() == "ATTITUDE")
    # what was lost: at most the last flush interval (plus the client's lag), in sim time
    assert seen_ms - last_ms < (FLUSH_S + 0.3) * float(SPEED) * 1000, (seen_ms, last_ms)
    assert any(m.get_type() == "HEARTBEAT" and m.base_mode & 128 for m in messages)   # flew armed
