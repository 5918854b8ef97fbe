"""UDP links to ground stations and the telemetry log (.tlog)."""

from __future__ import annotations

import os
import socket
import struct
from pathlib import Path

from .dialect import mavlink
from .signing import LinkSigning

Address = tuple[str, int]

MAX_DATAGRAM_BYTES = 1200
"""Queued frames go out together, as PX4 sends them, in datagrams of at most this
size (a single larger frame alone): one ``sendto`` per link and tick instead of one
per message, well under an Ethernet MTU and MAVSDK's 2 KiB receive buffer."""


MAX_PEERS = 16
"""Clients that connected to a link's local port and are answered (the oldest is dropped
beyond this): spoofed source addresses cannot grow the list without bound."""

_TLOG_STAMP = struct.Struct(">Q")


class TlogWriter:
    """The standard .tlog: each frame preceded by its 8-byte big-endian timestamp (µs).

    Records are kept in memory and written by :meth:`flush` (the node calls it every
    0.5 s of wall time) in one ``write`` of whole records, never through a buffer that
    could split one: a process killed at any moment (``kill -9``) leaves a file that
    reads back whole up to its last flush.
    """

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._fd: int | None = os.open(self.path, os.O_WRONLY | os.O_CREAT | os.O_APPEND, 0o644)
        self._pending: list[bytes] = []

    def write(self, timestamp_us: int, frame: bytes) -> None:
        self._pending += (_TLOG_STAMP.pack(timestamp_us), frame)

    def flush(self) -> None:
        if not self._pending or self._fd is None:
            return
        data = memoryview(b"".join(self._pending))
        self._pending.clear()
        while data:
            data = data[os.write(self._fd, data):]

    def close(self) -> None:
        if self._fd is not None:
            self.flush()
            os.close(self._fd)
            self._fd = None


class UdpLink:
    """One ground-station link: a UDP socket bound locally, sending to its peers.

    The peers are the configured remote (where QGroundControl or MAVSDK listen)
    plus every address that sent us a frame the link accepted (at most
    :data:`MAX_PEERS`), so a client that connects to our local port (``udpout:`` in
    pymavlink terms) is answered too. :attr:`signing` holds the link's signing policy,
    its counters and, on a signing link, the packer that signs its frames.
    """

    def __init__(self, name: str, local: Address, remote: Address | None,
                 signing: LinkSigning | None = None):
        self.name = name
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setblocking(False)
        self.sock.bind(local)
        self.local = self.sock.getsockname()
        self.remote = remote
        self.peers: dict[Address, None] = {}
        self.signing = signing if signing is not None else LinkSigning(name, "off", 0, self.local[0])
        self.parser = self.signing.parser()
        self._queue: list[bytes] = []
        self._queued_bytes = 0

    def targets(self) -> set[Address]:
        return set(self.peers) | ({self.remote} if self.remote else set())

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
        """Drain the socket; return the decoded messages. Bad frames (CRC, and on a
        signing link bad signatures, replays, dropped unsigned frames) are counted in
        ``signing.counters`` and dropped; so are, on a signing link, frames of messages
        this dialect does not know (their CRC and signature cannot be checked)."""
        messages = []
        checks, require = self.signing.checks, self.signing.policy == "require"
        while True:
            try:
                data, address = self.sock.recvfrom(65535)
            except (BlockingIOError, InterruptedError):
                return messages
            except OSError:
                continue        # e.g. ECONNREFUSED reported for an earlier send
            good = []
            for m in self._parse(data):
                if isinstance(m, mavlink.MAVLink_bad_data):
                    self.signing.count_bad_data(m.reason)
                elif not (checks and isinstance(m, mavlink.MAVLink_unknown)):
                    good.append(m)
            if good:
                # a require link answers only senders that signed (not a spoofed RADIO_STATUS)
                if address not in self.peers and (not require or any(m.get_signed() for m in good)):
                    if len(self.peers) >= MAX_PEERS:
                        del self.peers[next(iter(self.peers))]
                    self.peers[address] = None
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
            self.parser = self.signing.parser()
            return []

    def close(self) -> None:
        self.flush()
        self.sock.close()
