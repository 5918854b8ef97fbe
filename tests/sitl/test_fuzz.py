"""The SITL under fuzzed input while the vehicle hovers: malformed, truncated, concatenated
and random datagrams, then valid-CRC frames of random messages with random field values
(NaN, infinities, extremes), on the ground-station link and on the simulator's HIL port.

Through the malformed ones the vehicle keeps hovering: the simulator's true trajectory
(``--record``) stays at the hover point. Through the valid ones it keeps answering: after
every batch a PING is echoed and a PARAM_REQUEST_READ answered. Neither process dies or
prints a traceback. The GCS link accepts signing, so signed garbage goes through the
signature check and unsigned frames reach the handlers. (The autopilot's own HIL socket
takes datagrams from the simulator's address only; its decoder is fuzzed in tests/fuzz.)
"""

from __future__ import annotations

import csv
import math
import socket
import time

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pymavlink import mavutil

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.dialect import use_dialect
from autopilot.mavlink.signing import write_key
from gcs_tools.launcher import Sitl

from ..fuzz.frames import ALL_CLASSES, addressed, broken, frames, signed_frames
from .conftest import recv, sitl_options

SPEED = "10"
HOVER_ALT_M = 5.0
BATCHES = 60


@pytest.fixture(scope="module")
def hovering(tmp_path_factory):
    """A vehicle hovering at 5 m in Hold, its true trajectory recorded."""
    tmp = tmp_path_factory.mktemp("fuzz")
    key = tmp / "vehicle.key"
    write_key(key, bytes(range(32)))
    record = tmp / "truth.csv"
    use_dialect(make_current=False)
    # ground truth: "changes nothing" is asserted on the true trajectory to 5 cm, which the
    # estimate (the receiver's metre-level wander) cannot hold by design
    sitl = Sitl(sitl_options(speed=SPEED, record=record, signing_key=key, gcs_signing="accept",
                             state_source="ground-truth"))
    ep = sitl.start()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{ep.gcs_remote[1]}", dialect="sectorpilot",
                                      source_system=255, source_component=190)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        recv(conn, "HEARTBEAT")
        conn.mav.command_long_send(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        conn.mav.command_long_send(1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, math.nan, math.nan,
                                   math.nan, HOVER_ALT_M)
        recv(conn, "GLOBAL_POSITION_INT", 60, lambda m: abs(m.relative_alt / 1000 - HOVER_ALT_M) < 0.05
             and abs(m.vz) < 5)
        recv(conn, "HEARTBEAT", 20, lambda m: m.custom_mode == 0x03040000)     # Hold
        time.sleep(2.0)                                                         # settle
        yield sitl, ep, conn, raw, record
    finally:
        raw.close()
        conn.close()
        sitl.stop()


def sim_time_s(conn) -> float:
    return recv(conn, "ATTITUDE", 10).time_boot_ms / 1000.0


def still_answering(conn, seq: int) -> None:
    """A PING echoed, a PARAM_REQUEST_READ answered."""
    while conn.recv_match(blocking=False) is not None:
        pass
    conn.mav.ping_send(seq, seq & 0xFFFFFFFF, 0, 0)
    recv(conn, "PING", 10, lambda m: m.seq == seq & 0xFFFFFFFF and m.target_system == 255)
    conn.mav.param_request_read_send(1, 1, b"MPC_XY_CRUISE", -1)
    recv(conn, "PARAM_VALUE", 10, lambda m: m.param_id == "MPC_XY_CRUISE")


def blast(ep, raw, gcs: list[bytes], hil: list[bytes]) -> None:
    for datagram in gcs:
        raw.sendto(datagram, ep.gcs_local)
    for datagram in hil:
        raw.sendto(datagram, ("127.0.0.1", ep.hil_port))


def truth_between(record, t0: float, t1: float) -> list[dict]:
    time.sleep(1.5)                                     # the record is flushed every second
    with open(record, newline="") as f:
        rows = [{k: float(v) for k, v in r.items()} for r in csv.DictReader(f) if r["landed"]]
    return [r for r in rows if t0 <= r["t"] <= t1]


def assert_alive(sitl) -> None:
    assert sitl.poll() is None, sitl.poll()
    for child in (sitl.sim, sitl.autopilot):
        assert not any("Traceback" in line for line in child.tail), child.tail


MALFORMED = st.lists(st.one_of(broken(), st.binary(max_size=300), signed_frames()), min_size=1, max_size=6)
"""Frames that must change nothing: broken ones, garbage, and frames signed with another key."""


def test_it_keeps_hovering_through_malformed_frames(hovering):
    sitl, ep, conn, raw, record = hovering
    t0 = sim_time_s(conn)
    sent = []

    @settings(max_examples=BATCHES, deadline=None)
    @given(gcs=MALFORMED, hil=MALFORMED, concatenate=st.booleans())
    def batch(gcs, hil, concatenate):
        if concatenate:
            gcs, hil = [b"".join(gcs)], [b"".join(hil)]
        blast(ep, raw, gcs, hil)
        sent.append(len(gcs) + len(hil))
    batch()
    still_answering(conn, 1)
    t1 = sim_time_s(conn)
    rows = truth_between(record, t0, t1)
    assert sum(sent) >= BATCHES and t1 - t0 > 1.0 and len(rows) > 0.8 * (t1 - t0) / 0.02
    gcs = recv(conn, "LINK_SECURITY_STATUS", 10, lambda m: m.link_name == "gcs")
    assert gcs.bad_crc > 0 and gcs.bad_signature > 0, gcs        # the garbage did arrive
    for r in rows:
        assert abs(-r["down"] - HOVER_ALT_M) < 0.05 and math.hypot(r["north"], r["east"]) < 0.05, r
        assert math.hypot(r["vn"], r["ve"], r["vd"]) < 0.05, r
    assert_alive(sitl)


VALID = st.lists(st.one_of(frames(), addressed(ALL_CLASSES).map(
    lambda m: m.pack(mav.MAVLink(None, srcSystem=255, srcComponent=191)))), min_size=1, max_size=6)


def test_it_keeps_answering_through_valid_frames_of_random_messages(hovering):
    sitl, ep, conn, raw, record = hovering
    answered = []

    @settings(max_examples=BATCHES, deadline=None)
    @given(gcs=VALID, hil=VALID)
    def batch(gcs, hil):
        blast(ep, raw, [b"".join(gcs)] + gcs, [b"".join(hil)] + hil)
        still_answering(conn, len(answered) + 2)
        answered.append(True)
    batch()
    assert len(answered) >= BATCHES
    t0 = sim_time_s(conn)
    time.sleep(0.5)
    assert sim_time_s(conn) > t0                        # the lockstep still runs
    assert_alive(sitl)
