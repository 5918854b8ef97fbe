"""The fast lockstep decoder gives exactly what pymavlink's parser gives."""

import math

import pytest

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.fastpath import FrameDecoder

NAN21 = [math.nan] * 21


def frames():
    packer = mav.MAVLink(None, 1, 1)
    odo = mav.MAVLink_odometry_message(123456, 1, 1, 1.5, 2.5, -1.0, [1.0, 0.0, 0.0, 0.0], 0.1, 0.2, 0.3,
                                       0.01, 0.02, 0.03, NAN21, NAN21, 0, 6, 100)
    zero = mav.MAVLink_odometry_message(0, 1, 1, 0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0, 0, 0, 0, 0, 0,
                                        [0.0] * 21, [0.0] * 21, 0, 0, 0)   # heavily zero-truncated
    imu = mav.MAVLink_hil_sensor_message(123456, 0.1, 0.2, -9.8, 0.01, 0.02, 0.03, 0.2, 0.0, 0.4, 950.0,
                                         0.0, 500.0, 15.0, 7167, 0)
    hb = mav.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)
    return packer, [m.pack(packer) for m in (odo, zero, imu, hb)]


def same(a, b) -> bool:
    if isinstance(a, (list, tuple)):
        return len(a) == len(b) and all(same(x, y) for x, y in zip(a, b))
    return a == b or (isinstance(a, float) and math.isnan(a) and math.isnan(b))


def decoder(**kw):
    return FrameDecoder([mav.MAVLink_odometry_message, mav.MAVLink_hil_sensor_message],
                        mav.MAVLink(None), **kw)


def test_decoded_messages_equal_pymavlinks_field_by_field_including_truncated_payloads():
    _, data = frames()
    datagram = b"".join(data)
    fast = decoder().decode(datagram)
    slow = mav.MAVLink(None).parse_buffer(datagram)
    assert [m.get_type() for m in fast] == ["ODOMETRY", "ODOMETRY", "HIL_SENSOR", "HEARTBEAT"]
    for a, b in zip(fast, slow):
        for name in b.fieldnames:
            assert same(getattr(a, name), getattr(b, name)), (b.get_type(), name)


def test_a_frame_with_a_bad_crc_is_dropped_and_counted_the_rest_still_decodes():
    _, data = frames()
    corrupt = bytearray(data[0])
    corrupt[15] ^= 0xFF
    d = decoder()
    messages = d.decode(bytes(corrupt) + data[2])
    assert [m.get_type() for m in messages] == ["HIL_SENSOR"] and d.bad_frames == 1


@pytest.mark.parametrize("garbage", [b"", b"\x00" * 40, b"\xfd\x05", b"\xfd" + bytes(range(60)), bytes(range(256))])
def test_garbage_never_raises(garbage):
    _, data = frames()
    d = decoder()
    d.decode(garbage)
    assert [m.get_type() for m in d.decode(data[2])] == ["HIL_SENSOR"]


def test_lazy_messages_are_kept_and_built_only_when_asked():
    _, data = frames()
    d = FrameDecoder([mav.MAVLink_odometry_message], mav.MAVLink(None), lazy=[mav.MAVLink_hil_sensor_message])
    assert [m.get_type() for m in d.decode(data[0] + data[2])] == ["ODOMETRY"]
    imu = d.latest(mav.MAVLink_hil_sensor_message)
    assert imu.zacc == pytest.approx(-9.8) and imu.fields_updated == 7167
    assert d.latest(mav.MAVLink_hil_gps_message) is None


@pytest.mark.parametrize("controls", [[0.5, 0.25, 1.0, 0.0] + [0.0] * 12, [0.0] * 16, [1.0] * 16])
def test_encoded_frames_are_byte_for_byte_pymavlinks_and_count_seq(controls):
    from autopilot.mavlink.fastpath import FrameEncoder
    packer, encoder = mav.MAVLink(None, 7, 1), FrameEncoder(7, 1)
    cls = mav.MAVLink_hil_actuator_controls_message
    for seq, time_us in enumerate((0, 10_000, 2**40)):
        ours = encoder.frame(cls, time_us, 1, *controls, 129)
        packer.seq = seq                        # (pymavlink counts seq in MAVLink.send, not in pack)
        assert ours == cls(time_us, controls, 129, 1).pack(packer)
        (msg,) = mav.MAVLink(None).parse_buffer(ours)
        assert (msg.time_usec, msg.controls, msg.mode, msg.flags) == (time_us, controls, 129, 1)
