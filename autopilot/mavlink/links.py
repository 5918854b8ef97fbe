"""UDP links to ground stations and the telemetry log (.tlog)."""

from __future__ import annotations

import socket
import struct
from pathlib import Path

from .dialect import mavlink

Address = tuple[str, int]

MAX_DATAGRAM_BYTES = 1200
"""Queued frames go out together, as PX4 sends them, in datagrams of at most this
size (a single larger frame alone): one ``sendto`` per link and tick instead of one
per message, well under an Ethernet MTU and MAVSDK's 2 KiB receive buffer."""


class TlogWriter:
    """The standard .tlog: each frame preceded by its 8-byte big-endian timestamp (µs).

    Buffered; :meth:`flush_if_due` is called at least once a wall second by the
    node, so a killed process loses at most the last second.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._file = open(self.path, "ab")

    def write(self, timestamp_us: int, frame: bytes) -> None:
        self._file.write(struct.pack(">Q", timestamp_us) + frame)

    def flush(self) -> None:
        self._file.flush()

    def close(self) -> None:
        if not self._file.closed:
            self._file.flush()
            self._file.close()


class UdpLink:
    """One ground-station link: a UDP socket bound locally, sending to its peers.

    The peers are the configured remote (where QGroundControl or MAVSDK listen)
    plus every address that sent us a valid frame, so a client that connects to
    our local port (``udpout:`` in pymavlink terms) is answered too.
    """

    def __init__(self, name: str, local: Address, remote: Address | None):
        self.name = name
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.sock.bind(local)
        self.local = self.sock.getsockname()
        self.remote = remote
        self.peers: set[Address] = set()
        self.parser = mavlink.MAVLink(None)
        self.parser.robust_parsing = True
        self._queue: list[bytes] = []
        self._queued_bytes = 0

    def targets(self) -> set[Address]:
        return self.peers | ({self.remote} if self.remote else set())

    def send(self, frame: bytes) -> None:
        """Queue ``frame``; :meth:`flush` sends the queue."""
        if self._queued_bytes + len(frame) > MAX_DATAGRAM_BYTES:
            self.flush()
        self._queue.append(frame)
        self._queued_bytes += len(frame)

    def flush(self) -> None:
        """Send the queued frames as one datagram to every target."""
        if not self._queue:
            return
        datagram = b"".join(self._queue)
        self._queue.clear()
        self._queued_bytes = 0
        for address in self.targets():
            try:
                self.sock.sendto(datagram, address)
            except OSError:
                pass            # nobody listening (ICMP port unreachable) is not an error

    def receive(self) -> list:
        """Drain the socket; return the decoded messages (bad frames dropped)."""
        messages = []
        while True:
            try:
                data, address = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return messages
            except OSError:
                continue        # e.g. ECONNREFUSED reported for an earlier send
            good = [m for m in self._parse(data) if not isinstance(m, mavlink.MAVLink_bad_data)]
            if good:
                self.peers.add(address)
                messages.extend(good)

    def _parse(self, data: bytes) -> list:
        """The frames of one datagram. A UDP datagram holds whole frames, so nothing carries
        over: a truncated frame or a stray 0xFD in one datagram must not swallow the next."""
        p = self.parser
        p.buf, p.buf_index, p.expected_length, p.have_prefix_error = (
            bytearray(), 0, mavlink.HEADER_LEN_V1 + 2, False)
        try:
            return p.parse_buffer(data) or []
        except Exception:       # pymavlink raises on some malformed input even when robust
            self.parser = mavlink.MAVLink(None)
            self.parser.robust_parsing = True
            return []

    def close(self) -> None:
        self.flush()
        self.sock.close()
