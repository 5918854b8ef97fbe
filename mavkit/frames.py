"""The MAVLink 2 frame codec of the HIL link, from pymavlink's generated classes.

pymavlink's ``parse_buffer`` costs about 30 µs for an ODOMETRY frame and a
message object's ``pack`` about 5 µs, a large part of a lockstep step at 100x
real time. The HIL link carries a few known messages in whole frames, one
datagram per step, so both ends pack and split the frames themselves, with the
generated classes' own ``struct`` layouts and CRC_EXTRA; the bytes are those
of pymavlink (``tests/mavkit`` checks it). Nothing here knows a dialect: the
message classes, or a CRC_EXTRA map, come in as arguments
(``pymavlink.dialects.v20.common`` in the simulator, the generated sectorpilot
dialect in the autopilot).

- :class:`FrameEncoder`: unsigned frames of one system/component, counting ``seq``.
- :func:`sign_frame`: the signed copy of an unsigned frame (MAVLink 2 signing), the
  bytes pymavlink's signing ``pack`` gives, without packing the message again.
- :class:`FrameSplitter`: a datagram -> ``(msgid, payload)`` of its frames whose CRC
  checks, in order; bad CRCs counted and dropped. The one splitting loop of both ends.
- :class:`MessageLayout`: a payload -> a pymavlink message object.
- :class:`FrameDecoder`: a datagram -> message objects (the autopilot's end): known
  classes unpacked here, "lazy" classes kept as bytes until :meth:`FrameDecoder.latest`
  (:meth:`FrameDecoder.received` counts their arrivals),
  everything else handed to a pymavlink parser.

Signatures are not verified (the HIL link is unsigned); a signed frame is split and
CRC-checked like any other.
"""

from __future__ import annotations

import hashlib
import struct
from operator import itemgetter

from pymavlink.generator import mavcrc

__all__ = ["MAGIC_V2", "HEADER_LEN", "SIGNATURE_LEN", "crc_extras", "FrameEncoder", "sign_frame", "FrameSplitter",
           "MessageLayout", "FrameDecoder"]

MAGIC_V2 = 0xFD
HEADER_LEN = 10                 # magic, len, incompat, compat, seq, sysid, compid, msgid (3)
CRC_LEN = 2
SIGNATURE_LEN = 13
IFLAG_SIGNED = 0x01             # the only incompat flag MAVLink 2 defines
_MIN_FRAME = HEADER_LEN + CRC_LEN
_MAGIC_V2_BYTE = bytes((MAGIC_V2,))
_CRC = struct.Struct("<H")


def _x25crc(data: bytes, crc: int) -> int:
    """CRC-16/MCRF4XX of ``data`` from ``crc`` with pymavlink's ``x25crc`` (pure Python
    when fastcrc is not installed)."""
    acc = mavcrc.x25crc()
    acc.crc = crc
    acc.accumulate(data)
    return acc.crc


_mcrf4xx = getattr(mavcrc, "mcrf4xx", None) or _x25crc
"""``(data, crc) -> crc``: fastcrc's CRC-16/MCRF4XX when installed (a pymavlink dependency)."""


def crc_extras(message_classes) -> dict[int, int]:
    """``{msgid: CRC_EXTRA}`` of pymavlink message classes (e.g. ``mavlink_map.values()``)."""
    return {cls.id: cls.crc_extra for cls in message_classes}


class FrameEncoder:
    """Unsigned MAVLink 2 frames from one system/component, counting ``seq`` (mod 256)
    over every frame it packs; the same bytes as ``msg.pack(mav)`` without building a
    message object (HIL_ACTUATOR_CONTROLS: 5 µs -> 1.5 µs)."""

    def __init__(self, system_id: int, component_id: int):
        self.system_id, self.component_id, self.seq = system_id, component_id, 0
        self._layouts: dict[type, tuple] = {}

    # frame and frame_payload each run once or more per lockstep step: the three lines
    # that wrap the payload are written in both rather than paying for another call

    def frame(self, cls, *wire_fields) -> bytes:
        """A frame of ``cls`` from its fields in wire order (``cls.ordered_fieldnames``,
        arrays flattened)."""
        pack, ids_and_msgid, crc_extra = self._layouts.get(cls) or self._layout(cls)
        payload = pack(*wire_fields).rstrip(b"\0") or b"\0"   # MAVLink 2 drops trailing zeros
        body = bytes((len(payload), 0, 0, self.seq)) + ids_and_msgid + payload
        self.seq = (self.seq + 1) & 0xFF
        return _MAGIC_V2_BYTE + body + _CRC.pack(_mcrf4xx(crc_extra, _mcrf4xx(body, 0xFFFF)))

    def frame_payload(self, cls, payload: bytes) -> bytes:
        """A frame of ``cls`` around its packed (full-length) ``payload``."""
        _, ids_and_msgid, crc_extra = self._layouts.get(cls) or self._layout(cls)
        payload = payload.rstrip(b"\0") or b"\0"
        body = bytes((len(payload), 0, 0, self.seq)) + ids_and_msgid + payload
        self.seq = (self.seq + 1) & 0xFF
        return _MAGIC_V2_BYTE + body + _CRC.pack(_mcrf4xx(crc_extra, _mcrf4xx(body, 0xFFFF)))

    def _layout(self, cls) -> tuple:
        """``(pack, sysid compid msgid bytes, CRC_EXTRA byte)`` of ``cls``, cached."""
        layout = self._layouts[cls] = (
            cls.unpacker.pack,
            bytes((self.system_id, self.component_id)) + cls.id.to_bytes(3, "little"),
            bytes((cls.crc_extra,)))
        return layout


def sign_frame(frame: bytes, crc_extra: int, seq: int, key: bytes, link_id: int, timestamp: int) -> bytes:
    """The signed copy of the unsigned MAVLink 2 ``frame`` (of a message whose CRC_EXTRA is
    ``crc_extra``), numbered ``seq``: the incompat flag set, the CRC over the new header,
    then link id, the 48-bit ``timestamp`` (10 us units since 2015-01-01) and the first 6
    bytes of SHA-256(key + frame + link id + timestamp), as the MAVLink 2 signing
    specification and pymavlink's ``sign_packet`` have it. It saves packing the message
    again for each signing link (pymavlink's ``pack`` with signing: ~18 us a frame)."""
    body = bytearray(frame[1:-CRC_LEN])
    body[1] |= IFLAG_SIGNED
    body[3] = seq
    signed = b"".join((_MAGIC_V2_BYTE, body, _CRC.pack(_mcrf4xx(bytes((crc_extra,)), _mcrf4xx(body, 0xFFFF))),
                       bytes((link_id,)), timestamp.to_bytes(6, "little")))
    return signed + hashlib.sha256(key + signed).digest()[:6]


class FrameSplitter:
    """Splits datagrams into MAVLink 2 frames and checks their CRC.

    :meth:`split` returns ``(msgid, payload)`` for each frame of a message in
    ``crc_extras`` whose CRC is right, in datagram order (payloads as received:
    MAVLink 2 may have truncated their trailing zeros). A bad CRC is counted in
    :attr:`bad_frames` and the frame dropped. Splitting stops at a byte that does
    not start a MAVLink 2 frame (a MAVLink 1 frame, garbage), at unknown incompat
    flags, or at a frame that runs past the end. With ``keep_unchecked`` the
    bytes it could not check come out as ``(None, raw bytes)`` in their place: each
    frame of a message not in ``crc_extras``, and the rest of the datagram after
    splitting stopped; without, they are dropped. Never raises on any bytes.
    """

    def __init__(self, crc_extras: dict[int, int], keep_unchecked: bool = False):
        self.crc_extra_bytes = {msgid: bytes((extra,)) for msgid, extra in crc_extras.items()}
        self.keep_unchecked = keep_unchecked
        self.bad_frames = 0

    def split(self, data: bytes) -> list[tuple[int | None, bytes]]:
        frames, i, n = [], 0, len(data)
        extras, crc = self.crc_extra_bytes, _mcrf4xx
        while i < n:
            if data[i] != MAGIC_V2 or i + _MIN_FRAME > n or data[i + 2] & ~IFLAG_SIGNED:
                break
            body_end = i + HEADER_LEN + data[i + 1]
            end = body_end + CRC_LEN + (SIGNATURE_LEN if data[i + 2] else 0)
            if end > n:
                break
            msgid = data[i + 7] | data[i + 8] << 8 | data[i + 9] << 16
            extra = extras.get(msgid)
            if extra is None:
                if self.keep_unchecked:
                    frames.append((None, data[i:end]))
            elif data[body_end] | data[body_end + 1] << 8 == \
                    crc(extra, crc(data[i + 1:body_end], 0xFFFF)):
                frames.append((msgid, data[i + HEADER_LEN:body_end]))
            else:
                self.bad_frames += 1
            i = end
        else:
            return frames
        if self.keep_unchecked:
            frames.append((None, data[i:]))
        return frames


class MessageLayout:
    """How to rebuild a pymavlink message object of ``cls`` from its payload (possibly
    zero-truncated) with the class's own ``struct`` layout: the fields pymavlink's parser
    gives (arrays as tuples, char arrays as bytes without trailing NULs), without the
    frame header (``get_srcSystem()`` etc. are those of a new message)."""

    def __init__(self, cls):
        self.cls = cls
        self.size = cls.unpacker.size
        self._zeros = bytes(self.size)
        self._unpack_from = cls.unpacker.unpack_from
        # constructor arguments (cls.fieldnames order) picked from the flat wire-order
        # tuple: an index for one item (a scalar, a char array), a slice for an array
        selectors, i = {}, 0
        for name, items in zip(cls.ordered_fieldnames, cls.lengths):
            selectors[name] = i if items == 1 else slice(i, i + items)
            i += items
        picks = [selectors[name] for name in cls.fieldnames]
        self._pick = itemgetter(*picks) if len(picks) > 1 else (lambda flat: (flat[picks[0]],))
        self._chars = [k for k, kind in enumerate(cls.fieldtypes) if kind == "char"]
        if self._chars:
            self.build = self._build_with_chars

    def build(self, payload: bytes):
        """The message of ``payload`` (its bytes after the header, before the CRC)."""
        if len(payload) < self.size:
            payload += self._zeros[len(payload):]
        return self.cls(*self._pick(self._unpack_from(payload)))

    def _build_with_chars(self, payload: bytes):
        if len(payload) < self.size:
            payload += self._zeros[len(payload):]
        args = list(self._pick(self._unpack_from(payload)))
        for k in self._chars:
            args[k] = args[k].rstrip(b"\0")
        return self.cls(*args)


class FrameDecoder:
    """``decode(datagram)`` -> messages; ``latest(cls)`` for the ``lazy`` classes.

    Frames of ``message_classes`` are CRC-checked and unpacked here
    (:class:`MessageLayout`); frames of a ``lazy`` class are CRC-checked and kept, not
    unpacked: the newest is built only when asked for (telemetry reads the IMU at a
    few Hz, while it arrives at every step). Frames of any other message, and what
    :class:`FrameSplitter` cannot split (MAVLink 1 frames, garbage), go to the
    ``fallback`` pymavlink parser (``MAVLink(None)`` of the dialect, ideally with
    ``robust_parsing``), or are dropped without one. Frames with a bad CRC are dropped
    and counted in :attr:`bad_frames`. Never raises on any bytes.
    """

    def __init__(self, message_classes, fallback=None, lazy=()):
        self.layouts = {cls.id: MessageLayout(cls) for cls in (*message_classes, *lazy)}
        self._eager = {cls.id: self.layouts[cls.id] for cls in message_classes}
        self.fallback = fallback
        self.splitter = FrameSplitter(crc_extras((*message_classes, *lazy)),
                                      keep_unchecked=fallback is not None)
        self._latest: dict[int, bytes] = {}
        self._built: dict[int, object] = {}
        self._received: dict[int, int] = {}

    @property
    def bad_frames(self) -> int:
        """Frames of the classes decoded here dropped for a bad CRC, so far."""
        return self.splitter.bad_frames

    def latest(self, cls):
        """The newest message of a lazy class, or None if none has arrived."""
        built = self._built.get(cls.id)
        if built is None and cls.id in self._latest:
            built = self._built[cls.id] = self.layouts[cls.id].build(self._latest[cls.id])
        return built

    def received(self, cls) -> int:
        """How many frames of a lazy class have arrived so far (a change means a new one)."""
        return self._received.get(cls.id, 0)

    def decode(self, data: bytes) -> list:
        """The messages in one datagram, in its order (lazy classes left out)."""
        messages, eager = [], self._eager
        for msgid, payload in self.splitter.split(data):
            layout = eager.get(msgid)
            if layout is not None:
                messages.append(layout.build(payload))
            elif msgid is None:
                messages += self._slow(payload)
            else:                                       # a lazy class
                self._latest[msgid] = payload
                self._built.pop(msgid, None)
                self._received[msgid] = self._received.get(msgid, 0) + 1
        return messages

    def _slow(self, data: bytes) -> list:
        """The fallback parser's messages of ``data``; a datagram holds whole frames, so
        nothing of it is kept for the next one."""
        parser = self.fallback
        try:
            messages = [m for m in parser.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"]
        except Exception:       # malformed input never reaches the control loop
            messages = []
        parser.buf, parser.buf_index = bytearray(), 0
        return messages
