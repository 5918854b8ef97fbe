"""mavkit.frames against pymavlink: the same bytes out, the same messages in."""

from __future__ import annotations

import math
import random

import pytest
from pymavlink.dialects.v10 import common as v1
from pymavlink.dialects.v20 import common

from autopilot.mavlink.dialect import mavlink as sectorpilot
from mavkit import frames
from mavkit.frames import FrameDecoder, FrameEncoder, FrameSplitter, MessageLayout, crc_extras

NAN21 = [math.nan] * 21


def messages(d):
    """Messages of dialect ``d`` covering scalars, arrays, char arrays, extensions and
    payloads that MAVLink 2 truncates (trailing zeros)."""
    return [
        d.MAVLink_hil_sensor_message(123456, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.0, 0.4,
                                     950.0, 0.0, 500.0, 15.0, 7167, 0),
        d.MAVLink_odometry_message(2**40, 1, 1, 1.5, 2.5, -1.0, [1.0, 0.0, 0.0, 0.0], 0.1, 0.2,
                                   0.3, 0.01, 0.02, 0.03, NAN21, NAN21, 0, 6, 100),
        d.MAVLink_odometry_message(0, 1, 1, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0, 0, 0,
                                   [0.0] * 21, [0.0] * 21, 0, 0, 0),
        d.MAVLink_hil_gps_message(0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0),
        d.MAVLink_hil_actuator_controls_message(20_000, [0.25, 0.5, 0.75, 1.0] + [0.0] * 12, 129, 1),
        d.MAVLink_hil_actuator_controls_message(0, [0.0] * 16, 0, 0),
        d.MAVLink_heartbeat_message(2, 12, 129, 0, 4, 3),
        d.MAVLink_command_long_message(1, 1, 400, 0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        d.MAVLink_param_set_message(1, 1, b"MPC_XY_CRUISE", 5.0, 9),
        d.MAVLink_param_set_message(1, 1, b"SYS_FAILURE_EN16", 1.0, 6),   # char[16] full
    ]


def wire_fields(msg) -> list:
    """The fields of ``msg`` in wire order, arrays flattened, char arrays as bytes."""
    values = []
    for name in msg.ordered_fieldnames:
        value = getattr(msg, name)
        if isinstance(value, str):
            value = value.encode()
        values.extend(value if isinstance(value, list) else [value])
    return values


def same(a, b) -> bool:
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def assert_same_messages(ours, theirs):
    assert [m.get_type() for m in ours] == [m.get_type() for m in theirs]
    for a, b in zip(ours, theirs):
        for name in b.fieldnames:
            assert same(getattr(a, name), getattr(b, name)), (b.get_type(), name)


def packed(d, msgs, sysid=1, compid=1) -> list[bytes]:
    mav = d.MAVLink(None, sysid, compid)
    out = []
    for msg in msgs:
        out.append(msg.pack(mav))
        mav.seq = (mav.seq + 1) % 256     # pymavlink counts seq in MAVLink.send, not in pack
    return out


def fast_decoder(d=sectorpilot, fallback=True, **kw):
    return FrameDecoder([d.MAVLink_odometry_message, d.MAVLink_hil_sensor_message,
                         d.MAVLink_param_set_message], d.MAVLink(None) if fallback else None, **kw)


# --- encoding ---------------------------------------------------------------------------

@pytest.mark.parametrize("d", [common, sectorpilot], ids=["common", "sectorpilot"])
@pytest.mark.parametrize("ids", [(1, 1), (7, 200)])
def test_frames_are_byte_for_byte_pymavlinks_and_count_seq_through_the_wrap(d, ids):
    mav, encoder = d.MAVLink(None, *ids), FrameEncoder(*ids)
    msgs = messages(d)
    assert any(len(msg.pack(mav)) < 12 + type(msg).unpacker.size for msg in msgs)  # truncated ones
    for k in range(300):                                                     # seq 0..255, 0..43
        msg = msgs[k % len(msgs)]
        mav.seq = k % 256
        assert encoder.seq == k % 256
        expected = msg.pack(mav)
        if k % 2:
            assert encoder.frame(type(msg), *wire_fields(msg)) == expected
        else:
            payload = type(msg).unpacker.pack(*wire_fields(msg))
            assert encoder.frame_payload(type(msg), payload) == expected
    assert encoder.seq == 300 % 256


def test_the_dialects_own_messages_encode_as_pymavlink():
    msg = sectorpilot.MAVLink_sector_stability_status_message(1234, 2, 0.5, 0.1, 0.2, 0.3, 0.0,
                                                               0.0, 0)
    mav = sectorpilot.MAVLink(None, 1, 1)
    assert FrameEncoder(1, 1).frame(type(msg), *wire_fields(msg)) == msg.pack(mav)


def test_the_pure_python_crc_is_the_same_crc(monkeypatch):
    rng = random.Random(1)
    for _ in range(50):
        data, seed = rng.randbytes(rng.randint(0, 300)), rng.randrange(65536)
        assert frames._x25crc(data, seed) == frames._mcrf4xx(data, seed)
    monkeypatch.setattr(frames, "_mcrf4xx", frames._x25crc)
    data = b"".join(packed(common, messages(common)))
    encoder = FrameEncoder(1, 1)
    assert b"".join(encoder.frame(type(m), *wire_fields(m)) for m in messages(common)) == data
    assert len(FrameSplitter(crc_extras(common.mavlink_map.values())).split(data)) == 10


# --- splitting --------------------------------------------------------------------------

def common_splitter(**kw):
    return FrameSplitter(crc_extras(common.mavlink_map.values()), **kw)


def test_split_gives_the_payload_of_each_frame_in_order():
    msgs = messages(common)
    data = packed(common, msgs)
    split = common_splitter().split(b"".join(data))
    assert [msgid for msgid, _ in split] == [type(m).id for m in msgs]
    for (_, payload), frame in zip(split, data):
        assert payload == frame[10:-2] and len(payload) == frame[1]


def test_a_bad_crc_is_counted_and_dropped_and_the_rest_still_splits():
    data = packed(common, messages(common))
    corrupt = bytearray(data[0])
    corrupt[15] ^= 0xFF
    splitter = common_splitter()
    split = splitter.split(bytes(corrupt) + data[1] + data[0][:-1] + bytes([data[0][-1] ^ 1]))
    assert [msgid for msgid, _ in split] == [common.MAVLINK_MSG_ID_ODOMETRY]
    assert splitter.bad_frames == 2


def test_unchecked_bytes_are_dropped_or_kept_in_their_place():
    known = crc_extras([common.MAVLink_heartbeat_message])
    hb, cmd, hb2 = packed(common, [messages(common)[i] for i in (6, 7, 6)])
    v1_frame = packed(v1, [v1.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)])[0]
    data = hb + cmd + hb2 + v1_frame + hb
    assert [m for m, _ in FrameSplitter(known).split(data)] == [0, 0]
    kept = FrameSplitter(known, keep_unchecked=True).split(data)
    assert kept == [(0, hb[10:-2]), (None, cmd), (0, hb2[10:-2]), (None, v1_frame + hb)]


def test_signed_frames_are_split_and_crc_checked_signature_unverified():
    signer = common.MAVLink(None, 1, 1)
    signer.signing.secret_key, signer.signing.sign_outgoing = bytes(32), True
    signed = signer.hil_actuator_controls_encode(9, [0.5] * 16, 129, 1).pack(signer)
    assert signed[2] == common.MAVLINK_IFLAG_SIGNED and len(signed) == 12 + signed[1] + 13
    plain = packed(common, [messages(common)[6]])[0]
    split = common_splitter().split(signed + plain)
    assert split == [(common.MAVLINK_MSG_ID_HIL_ACTUATOR_CONTROLS, signed[10:-15]), (0, plain[10:-2])]
    decoded = FrameDecoder([common.MAVLink_hil_actuator_controls_message], common.MAVLink(None))
    (answer, heartbeat) = decoded.decode(signed + plain)
    assert answer.time_usec == 9 and answer.controls == (0.5,) * 16 and heartbeat.type == 2


def test_splitting_stops_at_unknown_incompat_flags_and_truncated_frames():
    hb = packed(common, [messages(common)[6]])[0]
    flagged = bytearray(hb)
    flagged[2] = 0x02
    splitter = common_splitter()
    assert splitter.split(hb + bytes(flagged) + hb) == [(0, hb[10:-2])]
    for cut in range(1, len(hb)):
        assert splitter.split(hb + hb[:cut]) == [(0, hb[10:-2])]
    assert splitter.bad_frames == 0


# --- decoding ---------------------------------------------------------------------------

@pytest.mark.parametrize("d", [common, sectorpilot], ids=["common", "sectorpilot"])
def test_decoded_messages_equal_pymavlinks_field_by_field(d):
    datagram = b"".join(packed(d, messages(d)))
    assert_same_messages(fast_decoder(d).decode(datagram), d.MAVLink(None).parse_buffer(datagram))


def test_message_layouts_build_what_the_simulator_will_receive():
    """COMMAND_LONG, PARAM_SET (char array) and HEARTBEAT from a common-dialect split."""
    wanted = [common.MAVLink_command_long_message, common.MAVLink_param_set_message,
              common.MAVLink_heartbeat_message]
    layouts = {cls.id: MessageLayout(cls) for cls in wanted}
    datagram = b"".join(packed(common, messages(common)))
    ours = [layouts[msgid].build(payload) for msgid, payload in common_splitter().split(datagram)
            if msgid in layouts]
    theirs = [m for m in common.MAVLink(None).parse_buffer(datagram) if type(m) in wanted]
    assert len(ours) == 4
    assert_same_messages(ours, theirs)
    assert ours[2].param_id == "MPC_XY_CRUISE" and ours[3].param_id == "SYS_FAILURE_EN16"


def test_a_bad_crc_is_dropped_and_counted_the_rest_still_decodes():
    data = packed(sectorpilot, messages(sectorpilot))
    corrupt = bytearray(data[1])
    corrupt[15] ^= 0xFF
    d = fast_decoder()
    assert [m.get_type() for m in d.decode(bytes(corrupt) + data[0])] == ["HIL_SENSOR"]
    assert d.bad_frames == 1


def test_other_messages_and_mavlink1_frames_go_to_the_fallback_in_order():
    odo, hb = packed(sectorpilot, [messages(sectorpilot)[i] for i in (1, 6)])
    hb_v1 = packed(v1, [v1.MAVLink_heartbeat_message(6, 8, 0, 0, 4, 3)])[0]
    d = fast_decoder()
    assert [m.get_type() for m in d.decode(hb + odo + hb_v1 + odo)] == \
        ["HEARTBEAT", "ODOMETRY", "HEARTBEAT", "ODOMETRY"]
    assert d.decode(hb_v1)[0].type == 6
    assert [m.get_type() for m in fast_decoder(fallback=False).decode(hb + odo + hb_v1 + odo)] == \
        ["ODOMETRY"]


def test_a_truncated_frame_is_dropped_and_does_not_spoil_the_next_datagram():
    odo, hb = packed(sectorpilot, [messages(sectorpilot)[i] for i in (1, 6)])
    d = fast_decoder()
    d.fallback.robust_parsing = True
    for frame in (odo, hb):
        for cut in (1, 5, 11, len(frame) - 1):
            assert [m.get_type() for m in d.decode(odo + frame[:cut])] == ["ODOMETRY"]
            assert [m.get_type() for m in d.decode(hb)] == ["HEARTBEAT"]


@pytest.mark.parametrize("robust", [False, True])
def test_garbage_never_raises(robust):
    datagram = b"".join(packed(sectorpilot, messages(sectorpilot)))
    d = fast_decoder(lazy=[sectorpilot.MAVLink_hil_gps_message])
    d.fallback.robust_parsing = robust
    splitter = common_splitter(keep_unchecked=True)
    rng = random.Random(0)
    for fixed in (b"", b"\x00" * 40, b"\xfd\x05", b"\xfd" + bytes(range(60)), bytes(range(256))):
        d.decode(fixed)
        splitter.split(fixed)
    for _ in range(2000):
        data = bytearray(datagram[:rng.randint(0, len(datagram))])
        for _ in range(rng.randint(0, 4)):
            if data:
                data[rng.randrange(len(data))] = rng.randrange(256)
        d.decode(bytes(data))
        splitter.split(bytes(data))
    assert [m.get_type() for m in d.decode(datagram)] == [m.get_type() for m in
                                                          sectorpilot.MAVLink(None).parse_buffer(
                                                              datagram) if m.get_type() != "HIL_GPS"]


def test_lazy_messages_are_kept_and_built_only_when_asked():
    odo, imu = packed(sectorpilot, [messages(sectorpilot)[i] for i in (1, 0)])
    d = FrameDecoder([sectorpilot.MAVLink_odometry_message], sectorpilot.MAVLink(None),
                     lazy=[sectorpilot.MAVLink_hil_sensor_message])
    assert d.latest(sectorpilot.MAVLink_hil_sensor_message) is None
    assert [m.get_type() for m in d.decode(odo + imu)] == ["ODOMETRY"]
    first = d.latest(sectorpilot.MAVLink_hil_sensor_message)
    assert first.zacc == pytest.approx(-9.8) and first.fields_updated == 7167
    assert d.latest(sectorpilot.MAVLink_hil_sensor_message) is first      # built once
    newer = sectorpilot.MAVLink_hil_sensor_message(7, *[0.0] * 13, 1, 0)
    d.decode(packed(sectorpilot, [newer])[0])
    assert d.latest(sectorpilot.MAVLink_hil_sensor_message).time_usec == 7
    assert d.latest(sectorpilot.MAVLink_hil_gps_message) is None


def test_sign_frame_gives_pymavlinks_signed_bytes_and_pymavlink_verifies_them():
    key = bytes(range(7, 39))
    plain = common.MAVLink(None, srcSystem=1, srcComponent=1)
    signer = common.MAVLink(None, srcSystem=1, srcComponent=1)
    signer.signing.secret_key, signer.signing.sign_outgoing, signer.signing.link_id = key, True, 3
    signer.signing.timestamp = 2 ** 40 + 12345
    receiver = common.MAVLink(None)
    receiver.signing.secret_key = key                   # no callback: unsigned frames refused
    messages = [common.MAVLink_heartbeat_message(2, 12, 81, 0x03040000, 4, 3),
                common.MAVLink_attitude_message(1234, 0.1, -0.2, 3.1, 0.0, 0.0, 0.0),
                common.MAVLink_statustext_message(6, b"x" * 50, 7, 1)]
    for seq, msg in enumerate(messages, start=250):
        plain.seq = 17
        signer.seq = seq % 256
        stamp = signer.signing.timestamp
        expected = msg.pack(signer)                     # pymavlink signs (and counts stamp up)
        got = frames.sign_frame(msg.pack(plain), msg.crc_extra, seq % 256, key, 3, stamp)
        assert got == expected
        decoded = receiver.parse_char(got)
        assert decoded is not None and decoded.get_signed() and decoded.get_link_id() == 3
