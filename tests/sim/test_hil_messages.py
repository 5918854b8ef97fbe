"""The HIL link's frames without sockets: encoding, decoding, units and frames."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from mavkit.geo import ned_to_geodetic
from sim import Measurement
from sim.attitude import quaternion_from_euler
from sim.hil_messages import (COMPONENT_ID, EARTH_FIELD_NED_GAUSS, FIELDS_UPDATED,
                              STANDARD_GRAVITY_M_S2, SYSTEM_ID, HilEncoder, Home, clamp_controls,
                              decode_datagram, isa_baro)

HOME = Home(47.0, 8.0, 400.0)


def measurement(position=(0.0, 0.0, 0.0), velocity=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0),
                rate=(0.0, 0.0, 0.0), force=(0.0, 0.0, -9.81)):
    return Measurement(0.0, position, velocity, euler, rate, False,
                       quaternion_from_euler(*euler), force)


def parse(data: bytes) -> dict:
    return {m.get_type(): m for m in mavlink.MAVLink(None).parse_buffer(data)}


def test_odometry_with_its_prebuilt_tail_matches_pymavlink():
    m = measurement((1.0, 2.0, -3.0), (0.1, -0.2, 0.3), (0.1, -0.2, 0.3), (0.01, 0.02, 0.03))
    mav = mavlink.MAVLink(None, SYSTEM_ID, COMPONENT_ID)
    expected = mav.odometry_encode(
        5, mavlink.MAV_FRAME_LOCAL_NED, mavlink.MAV_FRAME_LOCAL_NED, *m.position_ned_m,
        list(m.quaternion_wxyz), *m.velocity_ned_m_s, *m.body_rate_frd_rad_s,
        [math.nan] * 21, [math.nan] * 21, 0, mavlink.MAV_ESTIMATOR_TYPE_MOCAP, 0).pack(mav)
    assert HilEncoder(HOME).odometry(5, m) == expected


def test_hil_sensor_carries_the_imu_mag_and_isa_baro():
    m = measurement((0.0, 0.0, -12.0), euler=(0.0, 0.0, math.pi / 2), rate=(0.1, -0.2, 0.3),
                    force=(0.5, -0.25, -9.75))
    s = parse(HilEncoder(HOME).hil_sensor(1234, m))["HIL_SENSOR"]
    assert s.time_usec == 1234 and s.fields_updated == FIELDS_UPDATED == 7167 and s.id == 0
    assert (s.xacc, s.yacc, s.zacc) == pytest.approx((0.5, -0.25, -9.75), rel=1e-6)
    assert (s.xgyro, s.ygyro, s.zgyro) == pytest.approx((0.1, -0.2, 0.3), rel=1e-6)
    north, east, down = EARTH_FIELD_NED_GAUSS          # facing east: body x = east
    assert (s.xmag, s.ymag, s.zmag) == pytest.approx((east, -north, down), abs=1e-6)
    pressure_hPa, temperature_degC = isa_baro(412.0)
    assert s.abs_pressure == pytest.approx(pressure_hPa) and s.pressure_alt == 412.0
    assert s.temperature == pytest.approx(temperature_degC) and s.diff_pressure == 0.0


def test_isa_baro():
    assert isa_baro(0.0) == (1013.25, 15.0)
    assert isa_baro(1000.0)[0] == pytest.approx(898.75, abs=0.01)
    assert isa_baro(1e6)[0] == 0.0


def test_odometry_is_local_ned_float32():
    m = measurement((1.0, 2.0, -3.0), (0.1, -0.2, 0.3), (0.1, -0.2, 0.3), (0.01, 0.02, 0.03))
    o = parse(HilEncoder(HOME).odometry(5, m))["ODOMETRY"]
    assert (o.frame_id, o.child_frame_id) == (mavlink.MAV_FRAME_LOCAL_NED,) * 2
    assert o.estimator_type == mavlink.MAV_ESTIMATOR_TYPE_MOCAP
    assert (o.x, o.y, o.z, o.vx, o.vy, o.vz) == pytest.approx((1, 2, -3, 0.1, -0.2, 0.3), rel=1e-7)
    assert o.q == pytest.approx(m.quaternion_wxyz, rel=1e-7)
    assert (o.rollspeed, o.pitchspeed, o.yawspeed) == pytest.approx((0.01, 0.02, 0.03), rel=1e-7)
    assert all(math.isnan(c) for c in o.pose_covariance + o.velocity_covariance)


def test_hil_state_quaternion_units():
    m = measurement((10.0, -20.0, -5.0), (1.234, -0.5, 0.25), force=(0.0, 0.0, -9.81))
    e = HilEncoder(HOME, "hil_state_quaternion")
    h = parse(e.hil_state_quaternion(0, m, (0.0, 0.5, 0.0)))["HIL_STATE_QUATERNION"]
    lat, lon, alt = ned_to_geodetic(10.0, -20.0, -5.0, HOME)
    assert (h.lat, h.lon, h.alt) == (round(lat * 1e7), round(lon * 1e7), 405000)
    assert (h.vx, h.vy, h.vz) == (123, -50, 25)
    assert h.true_airspeed == h.ind_airspeed == round(100 * math.hypot(1.234, 1.0, 0.25))
    assert (h.xacc, h.yacc, h.zacc) == (0, 0, round(-9.81 / STANDARD_GRAVITY_M_S2 * 1000))


def test_hil_gps_fields_and_saturation():
    e = HilEncoder(HOME)
    g = parse(e.hil_gps(0, measurement(velocity=(0.0, -1.0, 0.5))))["HIL_GPS"]
    assert (g.fix_type, g.eph, g.epv, g.satellites_visible) == (3, 100, 100, 10)
    assert (g.vn, g.ve, g.vd, g.vel, g.cog) == (0, -100, 50, 100, 27000)
    assert (g.lat, g.lon, g.alt) == (470000000, 80000000, 400000)
    assert parse(e.hil_gps(0, measurement()))["HIL_GPS"].cog == 65535
    fast = parse(e.hil_gps(0, measurement(velocity=(1e4, 0.0, -1e4))))["HIL_GPS"]
    assert (fast.vn, fast.vd, fast.vel) == (32767, -32768, 65534)


def test_datagram_state_message_and_gps_rate():
    m = measurement()
    odom, hsq = HilEncoder(HOME), HilEncoder(HOME, "hil_state_quaternion")
    assert set(parse(odom.datagram(0, m))) == {"HIL_SENSOR", "ODOMETRY", "HIL_GPS"}
    assert set(parse(hsq.datagram(0, m))) == {"HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_GPS"}
    with_gps = [t for t in range(10_000, 1_000_001, 30_000) if "HIL_GPS" in parse(
        odom.datagram(t, m))]
    assert with_gps == [220_000, 400_000, 610_000, 820_000, 1_000_000]
    with pytest.raises(ValueError):
        HilEncoder(HOME, "hil_state")


def test_decode_finds_answers_after_other_frames():
    mav = mavlink.MAVLink(None, 1, 1)
    heartbeat = mav.heartbeat_encode(2, 12, 129, 0, 4).pack(mav)
    answer = mav.hil_actuator_controls_encode(20_000, [0.25, 0.5, 0.75, 1.0] + [0] * 12, 129,
                                              1).pack(mav)
    assert decode_datagram(heartbeat) == (True, [])
    assert decode_datagram(heartbeat + answer) == (True, [(20_000, (0.25, 0.5, 0.75, 1.0))])
    zeros = mav.hil_actuator_controls_encode(0, [0] * 16, 0, 0).pack(mav)   # payload truncated
    assert len(zeros) == 13 and decode_datagram(zeros) == (True, [(0, (0.0,) * 4)])


def test_only_a_common_message_with_a_good_crc_makes_a_datagram_valid():
    mav = mavlink.MAVLink(None, 1, 1)
    answer = mav.hil_actuator_controls_encode(7, [0.5] * 16, 129, 1).pack(mav)
    unknown = bytes([0xFD, 3, 0, 0, 0, 1, 1, 0x30, 0xF2, 0, 1, 2, 3, 0, 0])   # id 62000
    assert decode_datagram(unknown) == (False, [])
    assert decode_datagram(unknown + answer) == (True, [(7, (0.5,) * 4)])
    bad = answer[:-1] + bytes([answer[-1] ^ 1])
    assert decode_datagram(bad) == (False, [])
    assert decode_datagram(b"\xfe" + answer) == (False, [])


def test_clamp_controls():
    assert clamp_controls((0.0, 0.5, 1.0, 0.25)) == ((0.0, 0.5, 1.0, 0.25), False)
    assert clamp_controls((math.nan, math.inf, -math.inf, -0.5)) == ((0.0, 1.0, 0.0, 0.0), True)
    assert clamp_controls((1.5, 0.5, 0.5, 0.5)) == ((1.0, 0.5, 0.5, 0.5), True)
