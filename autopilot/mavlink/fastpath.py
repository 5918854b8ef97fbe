"""A fast decoder (and the answer's encoder) for the lockstep messages, built on
pymavlink's own definitions.

pymavlink's ``parse_buffer`` costs about 30 µs for an ODOMETRY frame, a third of
the whole step budget at 100x real time. The simulator link carries a few
known messages in whole frames, one datagram per step, so :class:`FrameDecoder`
splits a datagram into MAVLink 2 frames, checks each CRC with pymavlink's
CRC_EXTRA, and unpacks the payloads of the messages it was built for with the
generated classes' own ``struct`` layouts, returning ordinary pymavlink message
objects. Frames of any other message, MAVLink 1 frames and anything it cannot
split are handed to pymavlink's parser unchanged.
"""

from __future__ import annotations

import struct

from .dialect import mavlink as mav

MAGIC_V2 = 0xFD
HEADER_LEN = 10                 # magic .. msgid
SIGNATURE_LEN = 13
_CRC = struct.Struct("<H")


def _x25(data: bytes, crc: int) -> int:
    """pymavlink's pure-Python CRC-16/MCRF4XX, when fastcrc is not installed."""
    acc = mav.x25crc()
    acc.crc = crc
    acc.accumulate(data)
    return acc.crc


_mcrf4xx = mav.mcrf4xx or _x25


def _crc(body: bytes, crc_extra: int) -> int:
    return _mcrf4xx(bytes((crc_extra,)), _mcrf4xx(body, 0xFFFF))


class _Layout:
    """How to rebuild one message class from its (zero-truncated) payload."""

    def __init__(self, cls):
        self.cls = cls
        self.size = cls.unpacker.size
        self.unpack = cls.unpacker.unpack
        self.crc_extra = cls.crc_extra
        if "s" in cls.unpacker.format:
            raise ValueError(f"{cls.msgname}: char arrays are not handled by the fast path")
        # constructor arguments (cls.fieldnames order) picked from the flat wire-order
        # tuple: an index for a scalar, a slice for an array
        selectors, i = {}, 0
        for name, length in zip(cls.ordered_fieldnames, cls.array_lengths):
            selectors[name] = slice(i, i + length) if length else i
            i += max(length, 1)
        self.selectors = [selectors[name] for name in cls.fieldnames]

    def build(self, payload: bytes):
        if len(payload) < self.size:                # MAVLink 2 drops trailing zeros
            payload += bytes(self.size - len(payload))
        flat = self.unpack(payload[:self.size])
        return self.cls(*[flat[s] for s in self.selectors])


class FrameEncoder:
    """MAVLink 2 frames (unsigned) of one system/component, packed with the generated
    classes' own ``struct`` layouts and CRC_EXTRA: the same bytes as ``msg.pack``
    without building a message object (5 us -> 1.5 us for HIL_ACTUATOR_CONTROLS,
    once per step on the lockstep's critical path)."""

    def __init__(self, system_id: int, component_id: int):
        self.ids = bytes((system_id, component_id))
        self.seq = 0

    def frame(self, cls, *wire_fields) -> bytes:
        """A frame of ``cls`` from its fields in wire order (``cls.ordered_fieldnames``,
        arrays flattened); trailing zero bytes dropped, as MAVLink 2 requires."""
        payload = cls.unpacker.pack(*wire_fields).rstrip(b"\0") or b"\0"
        body = bytes((len(payload), 0, 0, self.seq)) + self.ids + cls.id.to_bytes(3, "little") + payload
        self.seq = (self.seq + 1) & 0xFF
        return b"\xfd" + body + _CRC.pack(_crc(body, cls.crc_extra))


class FrameDecoder:
    """``decode(datagram)`` -> messages; ``latest(cls)`` for the ``lazy`` classes.

    Frames of a lazy class are CRC-checked and kept, not unpacked: the newest is
    built only when asked for (telemetry reads the IMU at a few Hz, while it
    arrives at every step).
    """

    def __init__(self, message_classes, fallback: "mav.MAVLink", lazy=()):
        self.layouts = {cls.id: _Layout(cls) for cls in (*message_classes, *lazy)}
        self.lazy = {cls.id for cls in lazy}
        self.fallback = fallback
        self.bad_frames = 0
        self._latest: dict[int, bytes] = {}
        self._built: dict[int, object] = {}

    def latest(self, cls):
        """The newest message of a lazy class, or None if none has arrived."""
        built = self._built.get(cls.id)
        if built is None and cls.id in self._latest:
            built = self._built[cls.id] = self.layouts[cls.id].build(self._latest[cls.id])
        return built

    def decode(self, data: bytes) -> list:
        """The messages in one datagram (frames with a bad CRC are dropped and counted)."""
        messages, i, n = [], 0, len(data)
        while i < n:
            if data[i] != MAGIC_V2 or i + HEADER_LEN + 2 > n:
                return messages + self._slow(data[i:])
            length = data[i + 1]
            end = i + HEADER_LEN + length + 2 + (SIGNATURE_LEN if data[i + 2] & 1 else 0)
            if end > n:
                return messages + self._slow(data[i:])
            msgid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
            layout = self.layouts.get(msgid)
            if layout is None:
                messages += self._slow(data[i:end])
            else:
                body_end = i + HEADER_LEN + length
                (crc,) = _CRC.unpack_from(data, body_end)
                if crc != _crc(data[i + 1:body_end], layout.crc_extra):
                    self.bad_frames += 1
                elif msgid in self.lazy:
                    self._latest[msgid] = data[i + HEADER_LEN:body_end]
                    self._built.pop(msgid, None)
                else:
                    messages.append(layout.build(data[i + HEADER_LEN:body_end]))
            i = end
        return messages

    def _slow(self, data: bytes) -> list:
        messages = parse_datagram(self.fallback, data)
        return [m for m in messages if not isinstance(m, mav.MAVLink_bad_data)]


def parse_datagram(parser: "mav.MAVLink", data: bytes) -> list:
    """pymavlink's ``parse_buffer`` on the frames of one datagram, nothing carried over from
    the previous one: a UDP datagram holds whole frames, so a truncated frame or a stray 0xFD
    in one must not swallow the next. Robust parsing gives bad frames as ``BAD_DATA``;
    input pymavlink raises on anyway gives []."""
    parser.buf, parser.buf_index, parser.expected_length, parser.have_prefix_error = (
        bytearray(), 0, mav.HEADER_LEN_V1 + 2, False)
    try:
        return parser.parse_buffer(data) or []
    except Exception:           # malformed input never reaches the control loop
        return []
