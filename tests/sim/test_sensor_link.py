"""The HIL link fed by the sensor models (``python -m sim --sensors realistic``, the default):
HIL_SENSOR and HIL_GPS carry what ``sim.sensors`` delivers, sensor failures act on the
models, and the truth goes out uncorrupted as HIL_STATE_QUATERNION in every datagram.

Hummingbird: Ts = 10 ms; magnetometer and barometer at 50 Hz (every other step), GPS at
5 Hz delivered 110 ms after the instant it describes.
"""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common as mavlink

from airframes import G_M_S2
from mavkit.geo import geodetic_to_ned
from sim.hil_messages import ACCEL_UPDATED, BARO_UPDATED, GYRO_UPDATED, MAG_UPDATED, Home
from sim.sensors import SensorParams

from .world_link import WorldLink, by_type

IMU = ACCEL_UPDATED | GYRO_UPDATED


def test_hil_sensor_carries_the_models_noise_and_their_rates():
    link = WorldLink(sensors=SensorParams(), truth=True, seed=3)
    sent = [by_type(d) for d in link.run(40)]
    bits = [m["HIL_SENSOR"].fields_updated for m in sent]
    assert all(b & IMU == IMU for b in bits)
    assert [bool(b & MAG_UPDATED) for b in bits[:6]] == [True, False] * 3       # 50 Hz
    assert [bool(b & BARO_UPDATED) for b in bits[:6]] == [True, False] * 3
    without_mag = sent[1]["HIL_SENSOR"]
    assert math.isnan(without_mag.xmag) and math.isnan(without_mag.abs_pressure)
    zacc = [m["HIL_SENSOR"].zacc for m in sent]
    assert len(set(zacc)) == len(zacc), "white noise never repeats a value"
    assert sum(zacc) / len(zacc) == pytest.approx(-G_M_S2, abs=0.5)          # hovering, biased


def test_hil_gps_at_5_hz_after_its_latency_with_the_receivers_accuracy():
    link = WorldLink(sensors=SensorParams(), truth=True, seed=3)
    sent = [by_type(d) for d in link.run(70)]
    with_gps = [k for k, m in enumerate(sent) if "HIL_GPS" in m]
    assert with_gps == [11, 31, 51]             # fixes of t = 0, 0.2, 0.4 s, 110 ms later
    gps = sent[11]["HIL_GPS"]
    p = SensorParams().gps
    assert (gps.eph, gps.epv) == (round(p.sigma_horizontal_m * 100), round(p.sigma_vertical_m * 100))
    assert gps.fix_type == 3 and gps.satellites_visible == 10
    north, east, down = geodetic_to_ned(gps.lat * 1e-7, gps.lon * 1e-7, gps.alt * 1e-3, Home())
    assert math.dist((north, east, down), (0.0, 0.0, -10.0)) < 10.0


def test_gps_off_on_the_models_stops_hil_gps_and_ideal_sensors_are_exact():
    link = WorldLink("gps:0:off@0.5", sensors=SensorParams.ideal(), truth=True)
    sent = [by_type(d) for d in link.run(120)]
    with_gps = [k for k, m in enumerate(sent) if "HIL_GPS" in m]
    assert with_gps == [0, 20, 40]              # ideal: no latency; off from t = 0.5 s
    assert math.isnan(sent[60]["ODOMETRY"].x)   # the state message loses what GPS observed
    s = sent[0]["HIL_SENSOR"]
    assert s.zacc == pytest.approx(-G_M_S2, abs=1e-5) and s.xgyro == 0.0


def test_gyro_stuck_repeats_the_models_sample():
    link = WorldLink("gyro:0:stuck@0.1", sensors=SensorParams(), truth=True)
    sent = [by_type(d)["HIL_SENSOR"] for d in link.run(40)]
    stuck = [(m.xgyro, m.ygyro, m.zgyro) for m in sent[10:]]
    assert len(set(stuck)) == 1
    assert len({(m.xgyro, m.ygyro, m.zgyro) for m in sent[:10]}) == 10


def test_the_truth_goes_out_in_every_datagram_uncorrupted():
    link = WorldLink("gps:0:wrong@0", "gyro:0:garbage@0", sensors=SensorParams(), truth=True,
                     velocity_ned_m_s=(1.0, 0.0, 0.0))
    for k in range(30):
        truth = link.sim.truth()
        msgs = by_type(link.step())
        hsq = msgs["HIL_STATE_QUATERNION"]
        assert hsq.time_usec == msgs["HIL_SENSOR"].time_usec == k * link.Ts_us
        north, east, down = geodetic_to_ned(hsq.lat * 1e-7, hsq.lon * 1e-7, hsq.alt * 1e-3, Home())
        assert math.dist((north, east, down), truth.position_ned_m) < 0.02      # degE7 / mm
        assert hsq.vx == round(truth.velocity_ned_m_s[0] * 100)
        assert hsq.attitude_quaternion == pytest.approx(list(truth.quaternion_wxyz), abs=1e-6)


def test_sim_gps_used_reaches_the_receiver_model():
    link = WorldLink(sensors=SensorParams(), truth=True)
    link.run(1, after=link.param_set("SIM_GPS_USED", struct_int(3), mavlink.MAV_PARAM_TYPE_INT32))
    sent = [by_type(d) for d in link.run(40)]
    fixes = [m["HIL_GPS"] for m in sent if "HIL_GPS" in m]
    assert fixes and all(f.fix_type == 0 and f.satellites_visible == 3 and f.eph == 10000
                         for f in fixes)


def struct_int(value: int) -> float:
    from .world_link import int32_bits
    return int32_bits(value)
