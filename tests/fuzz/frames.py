"""Hypothesis strategies for MAVLink 2 frames: valid-CRC frames of any message of the dialect
with any field values the wire can carry (NaN, infinities, the extremes of every integer
type, arbitrary char arrays), and the ways a frame goes bad (truncated, bit flips, garbage,
concatenations). Frames are packed by pymavlink (``MAVLink_message._pack``), not by the
product's encoders."""

from __future__ import annotations

import math
import re

from hypothesis import strategies as st

from autopilot.mavlink.dialect import mavlink as mav

INT_RANGES = {"b": (-2 ** 7, 2 ** 7 - 1), "B": (0, 2 ** 8 - 1), "h": (-2 ** 15, 2 ** 15 - 1),
              "H": (0, 2 ** 16 - 1), "i": (-2 ** 31, 2 ** 31 - 1), "I": (0, 2 ** 32 - 1),
              "q": (-2 ** 63, 2 ** 63 - 1), "Q": (0, 2 ** 64 - 1)}
SPECIAL_FLOATS = [math.nan, math.inf, -math.inf, 0.0, -0.0, 3.4028234663852886e38,
                  -3.4028234663852886e38, 1.401298464324817e-45, 1.0, -1.0]
ALL_CLASSES = sorted(mav.mavlink_map.values(), key=lambda cls: cls.id)


def _scalar(code: str):
    if code == "f":
        return st.one_of(st.sampled_from(SPECIAL_FLOATS), st.floats(width=32))
    if code == "d":
        return st.one_of(st.sampled_from(SPECIAL_FLOATS + [1.7976931348623157e308]), st.floats())
    lo, hi = INT_RANGES[code]
    return st.one_of(st.sampled_from(sorted({lo, hi, 0, 1, min(hi, 255)})), st.integers(lo, hi))


def wire_values(cls):
    """The flat wire-order values of one ``cls`` payload (``cls.unpacker.pack`` order)."""
    parts = []
    for count, code in re.findall(r"(\d*)([a-zA-Z])", cls.unpacker.format):
        n = int(count or 1)
        if code == "s":
            parts.append(st.binary(min_size=n, max_size=n))
        else:
            parts += [_scalar(code)] * n
    return st.tuples(*parts)


def payloads(cls):
    return wire_values(cls).map(lambda values: cls.unpacker.pack(*values))


def frame(cls, payload: bytes, packer=None) -> bytes:
    """A valid MAVLink 2 frame of ``cls`` around ``payload``, packed by pymavlink (trailing
    zeros dropped, CRC with CRC_EXTRA; signed if ``packer`` signs)."""
    packer = packer or mav.MAVLink(None, srcSystem=255, srcComponent=190)
    return mav.MAVLink_message(cls.id, cls.msgname)._pack(packer, cls.crc_extra, payload)


def frames(classes=ALL_CLASSES):
    """Valid frames of a class drawn from ``classes``."""
    return st.sampled_from(list(classes)).flatmap(lambda cls: payloads(cls).map(lambda p: frame(cls, p)))


@st.composite
def signed_frames(draw, classes=ALL_CLASSES):
    """Valid-CRC frames signed by pymavlink with a random key, link id and timestamp."""
    cls = draw(st.sampled_from(list(classes)))
    packer = mav.MAVLink(None, srcSystem=draw(st.integers(0, 255)), srcComponent=draw(st.integers(0, 255)))
    packer.signing.secret_key = draw(st.binary(min_size=32, max_size=32))
    packer.signing.sign_outgoing = True
    packer.signing.link_id = draw(st.integers(0, 255))
    packer.signing.timestamp = draw(st.integers(0, 2 ** 48 - 2))
    return frame(cls, draw(payloads(cls)), packer)


@st.composite
def addressed(draw, classes, sysid: int = 1, compid: int = 1):
    """A pymavlink message of one of ``classes`` with random fields, addressed to ``sysid``
    (component ``compid`` or 0) where the message has a target; pack it to send it."""
    cls = draw(st.sampled_from(list(classes)))
    msg = mav.MAVLink(None).parse_char(frame(cls, draw(payloads(cls))))
    assert msg is not None and msg.get_msgId() == cls.id, msg
    if hasattr(msg, "target_system"):
        msg.target_system = sysid
    if hasattr(msg, "target_component"):
        msg.target_component = draw(st.sampled_from([0, compid]))
    return msg


@st.composite
def broken(draw, valid=frames()):
    """A frame gone bad: truncated, a flipped byte, an impossible length or flag, or garbage."""
    f = bytearray(draw(valid))
    how = draw(st.sampled_from(["truncate", "flip", "length", "incompat", "garbage", "marker"]))
    if how == "truncate":
        return bytes(f[:draw(st.integers(0, len(f) - 1))])
    if how == "flip":
        i = draw(st.integers(0, len(f) - 1))
        f[i] ^= draw(st.integers(1, 255))
    elif how == "length":
        f[1] = draw(st.integers(0, 255))
    elif how == "incompat":
        f[2] = draw(st.integers(1, 255))
    elif how == "marker":
        return b"\xfd" + draw(st.binary(max_size=300))
    else:
        return draw(st.binary(max_size=600))
    return bytes(f)


def datagrams(valid=frames()):
    """What one UDP datagram may hold: valid and broken frames and garbage, concatenated."""
    return st.lists(st.one_of(valid, broken(valid), st.binary(max_size=64)), max_size=6).map(b"".join)


def same_fields(a, b) -> bool:
    """Two pymavlink messages of the same type with the same field values (NaN == NaN)."""
    def norm(v):
        if isinstance(v, float) and math.isnan(v):
            return "nan"
        if isinstance(v, (list, tuple)):
            return [norm(x) for x in v]
        return v
    return a.get_type() == b.get_type() and all(
        norm(getattr(a, n)) == norm(getattr(b, n)) for n in a.get_fieldnames())
