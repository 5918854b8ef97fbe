"""Ground-station links: queued frames leave together, in datagrams a client splits."""

from __future__ import annotations

import socket

from pymavlink import mavutil

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.links import MAX_DATAGRAM_BYTES, UdpLink
from gcs_tools.launcher import free_udp_port


def frames(n: int) -> list[bytes]:
    packer = mav.MAVLink(None, srcSystem=1, srcComponent=1)
    return [mav.MAVLink_statustext_message(mav.MAV_SEVERITY_INFO, f"message {i}".encode(), 0, 0)
            .pack(packer) for i in range(n)]


def test_queued_frames_go_out_in_few_datagrams_of_bounded_size():
    sink = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    sink.bind(("127.0.0.1", 0))
    sink.settimeout(2.0)
    link = UdpLink("gcs", ("127.0.0.1", 0), sink.getsockname())
    try:
        sent = frames(40)
        for frame in sent:
            link.send(frame)
        link.flush()
        link.flush()                                    # nothing queued: nothing sent
        datagrams = []
        sink.settimeout(0.5)
        try:
            while True:
                datagrams.append(sink.recv(65535))
        except socket.timeout:
            pass
        assert b"".join(datagrams) == b"".join(sent)
        assert all(len(d) <= MAX_DATAGRAM_BYTES for d in datagrams)
        per_datagram = MAX_DATAGRAM_BYTES // len(sent[0])
        assert len(datagrams) == -(-len(sent) // per_datagram)
    finally:
        link.close()
        sink.close()


def test_pymavlink_reads_every_frame_of_a_bundled_datagram_in_order():
    port = free_udp_port()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255)
    link = UdpLink("gcs", ("127.0.0.1", 0), ("127.0.0.1", port))
    try:
        for frame in frames(12):
            link.send(frame)
        link.flush()
        texts = []
        while len(texts) < 12:
            msg = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=2.0)
            assert msg is not None, texts
            texts.append(msg.text)
        assert texts == [f"message {i}" for i in range(12)]
    finally:
        link.close()
        conn.close()
