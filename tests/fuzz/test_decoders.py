"""Property-based fuzzing of the frame decoders: the simulator link's FrameDecoder (the
autopilot's end), ``sim.hil_messages.decode_datagram`` (the simulator's end) and a
ground-station link's parser (``UdpLink._parse``, plain and signing). On any bytes they
never raise; every valid frame in front of the first bad byte comes out exactly as pymavlink
reads it; one datagram's garbage never changes how the next one reads."""

from __future__ import annotations

from hypothesis import example, given
from hypothesis import strategies as st

from autopilot.mavlink.dialect import mavlink as mav
from mavkit.frames import FrameDecoder
from autopilot.mavlink.links import UdpLink
from autopilot.mavlink.signing import LinkSigning
from sim.hil_messages import decode_datagram

from .frames import ALL_CLASSES, broken, datagrams, frame, frames, payloads, same_fields

LOCKSTEP = [mav.MAVLink_odometry_message, mav.MAVLink_hil_state_quaternion_message]
LAZY = [mav.MAVLink_hil_sensor_message, mav.MAVLink_hil_gps_message]
HIL_CLASSES = LOCKSTEP + LAZY + [mav.MAVLink_heartbeat_message, mav.MAVLink_hil_actuator_controls_message,
                                 mav.MAVLink_statustext_message, mav.MAVLink_command_long_message]
ACTUATOR = mav.MAVLink_hil_actuator_controls_message


def hil_decoder() -> FrameDecoder:
    """Built as the autopilot's simulator link builds it."""
    fallback = mav.MAVLink(None)
    fallback.robust_parsing = True
    return FrameDecoder(LOCKSTEP, fallback, lazy=LAZY)


def pymavlink_messages(data: bytes) -> list:
    parser = mav.MAVLink(None)
    parser.robust_parsing = True
    return [m for m in parser.parse_buffer(data) or [] if not isinstance(m, mav.MAVLink_bad_data)]


# -- the autopilot's simulator link ---------------------------------------------------------------
@given(datagrams(frames(HIL_CLASSES)))
def test_frame_decoder_never_raises(data):
    decoder = hil_decoder()
    for msg in decoder.decode(data):
        assert msg.get_type() != "BAD_DATA"
    for cls in LAZY:
        decoder.latest(cls)


@given(st.lists(frames(HIL_CLASSES), min_size=1, max_size=6))
def test_frame_decoder_reads_valid_frames_as_pymavlink_does(valid):
    decoder = hil_decoder()
    got = decoder.decode(b"".join(valid))
    expected = pymavlink_messages(b"".join(valid))
    lazy_ids = {cls.id for cls in LAZY}
    assert len(got) == sum(m.get_msgId() not in lazy_ids for m in expected)
    eager = [m for m in expected if m.get_msgId() not in lazy_ids]
    assert all(same_fields(a, b) for a, b in zip(got, eager))
    for cls in LAZY:
        of_cls = [m for m in expected if m.get_msgId() == cls.id]
        latest = decoder.latest(cls)
        assert (latest is None) == (not of_cls)
        if of_cls:
            assert same_fields(latest, of_cls[-1])


@given(st.lists(frames(HIL_CLASSES), min_size=1, max_size=3), st.one_of(broken(frames(HIL_CLASSES)),
                                                                        st.binary(max_size=64)))
def test_frame_decoder_garbage_after_valid_frames_keeps_them(valid, garbage):
    got = hil_decoder().decode(b"".join(valid) + garbage)
    expected = hil_decoder().decode(b"".join(valid))
    assert len(got) >= len(expected)
    assert all(same_fields(a, b) for a, b in zip(got, expected))


HEARTBEAT = frame(mav.MAVLink_heartbeat_message, mav.MAVLink_heartbeat_message.unpacker.pack(0, 6, 8, 0, 4, 3))


@given(datagrams(frames(HIL_CLASSES)), st.lists(frames(HIL_CLASSES), min_size=1, max_size=3))
@example(b"\xfd", [HEARTBEAT])         # was: the stray 0xFD waited in the fallback and ate it
def test_frame_decoder_one_datagram_does_not_swallow_the_next(first, second):
    decoder = hil_decoder()
    decoder.decode(first)
    got = decoder.decode(b"".join(second))
    expected = hil_decoder().decode(b"".join(second))
    assert len(got) == len(expected) and all(same_fields(a, b) for a, b in zip(got, expected))


# -- the simulator's end -------------------------------------------------------------------------
@given(datagrams(frames(HIL_CLASSES)))
def test_decode_datagram_never_raises(data):
    valid, answers = decode_datagram(data)
    assert isinstance(valid, bool)
    for time_usec, controls in answers:
        assert isinstance(time_usec, int) and len(controls) == 4


@given(st.lists(payloads(ACTUATOR), min_size=1, max_size=4), st.binary(max_size=64))
def test_decode_datagram_reads_every_answer_in_front_of_garbage(payload_list, garbage):
    data = b"".join(frame(ACTUATOR, p) for p in payload_list)
    valid, answers = decode_datagram(data + garbage)
    assert valid
    expected = [m for m in pymavlink_messages(data)]
    assert len(answers) >= len(expected)
    for (time_usec, controls), m in zip(answers, expected):
        assert time_usec == m.time_usec
        assert [repr(c) for c in controls] == [repr(c) for c in m.controls[:4]]


# -- a ground-station link ------------------------------------------------------------------------
def _link(policy: str) -> UdpLink:
    link = UdpLink.__new__(UdpLink)         # the parser alone: no socket needed
    link.signing = LinkSigning("gcs", policy, 0, "127.0.0.1")
    link.parser = link.signing.parser()
    return link


@given(st.sampled_from(["off", "accept", "require"]), datagrams())
def test_link_parser_never_raises(policy, data):
    for msg in _link(policy)._parse(data):
        assert msg.get_type()


@given(st.lists(frames(ALL_CLASSES), min_size=1, max_size=4), datagrams())
def test_link_parser_reads_valid_frames_and_forgets_garbage(valid, garbage):
    link = _link("off")
    link._parse(garbage)
    got = [m for m in link._parse(b"".join(valid)) if m.get_type() != "BAD_DATA"]
    expected = pymavlink_messages(b"".join(valid))
    assert len(got) == len(expected) and all(same_fields(a, b) for a, b in zip(got, expected))
