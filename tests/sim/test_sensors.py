"""The sensor models of sim/sensors.py: statistics, timing, determinism and failures."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest

from sim import Simulator
from sim.attitude import ned_to_body, quaternion_from_euler
from sim.hil_messages import isa_baro
from sim.measurement import N_Y, Y_BODY_RATE, Y_POSITION, Y_QUATERNION, Y_SPECIFIC_FORCE, Y_VELOCITY
from sim.sensors import (FAILURE_DELAYED, FAILURE_GARBAGE, FAILURE_INTERMITTENT, FAILURE_OFF,
                         FAILURE_OK, FAILURE_SLOW, FAILURE_STUCK, FAILURE_WRONG, GPS_FIX_3D,
                         GPS_FIX_NONE, FailureEffects, SensorParams, Sensors,
                         isa_altitude_m)

G = 9.80665
TS = 0.01
HOME = (47.397742, 8.545594, 488.0)


def signals(position=(0.0, 0.0, -1.0), velocity=(0.0, 0.0, 0.0), euler=(0.0, 0.0, 0.0),
            rates=(0.0, 0.0, 0.0), specific_force=(0.0, 0.0, -G)):
    """A signal vector laid out as sim.measurement says."""
    y = [0.0] * N_Y
    y[Y_POSITION], y[Y_VELOCITY], y[Y_BODY_RATE] = position, velocity, rates
    y[6:9] = euler
    y[Y_SPECIFIC_FORCE] = specific_force
    y[Y_QUATERNION] = quaternion_from_euler(*euler)
    return y


def run(sensors, n, y=None, t0=0.0, dt=TS):
    """``n`` samples at ``dt`` of a constant (or per-step ``y(t)``) truth."""
    out = []
    for i in range(n):
        t = t0 + i * dt
        out.append(sensors.sample(t, y(t) if callable(y) else (y or signals())))
    return out


# ---- ideal sensors and the models --------------------------------------------------------

def test_ideal_sensors_deliver_the_exact_truth_of_a_flying_simulator():
    sim = Simulator("hummingbird", start_hovering=True, initial_position_ned_m=(1.0, 2.0, -3.0),
                    initial_yaw_rad=0.7)
    sensors = Sensors(SensorParams.ideal(), seed=4, imu_period_s=TS)
    field = sensors.mag.field_ned_gauss
    gps_times = []
    for step in range(60):
        sim.advance([1.25, 1.15, 1.2, 1.2], TS)       # uneven: it rolls, pitches and yaws
        y = sim.true_signals()[0]
        r = sensors.sample(sim.time_s, y)
        assert r.gyro_frd_rad_s == tuple(y[Y_BODY_RATE])
        assert r.accel_frd_m_s2 == tuple(y[Y_SPECIFIC_FORCE])
        if r.mag_frd_gauss is not None:
            assert r.mag_frd_gauss == pytest.approx(ned_to_body(*y[Y_QUATERNION], *field), abs=1e-15)
        if r.baro is not None:
            assert r.baro.pressure_hPa == isa_baro(HOME[2] - y[2])[0]
            assert r.baro.pressure_alt_m == pytest.approx(HOME[2] - y[2], abs=1e-6)
        if r.gps is not None:
            gps_times.append(r.gps.time_s)
            assert r.gps.sample_time_s == r.gps.time_s          # no latency
            assert r.gps.position_ned_m == tuple(y[Y_POSITION])
            assert r.gps.velocity_ned_m_s == tuple(y[Y_VELOCITY])
            assert (r.gps.fix_type, r.gps.satellites_used) == (GPS_FIX_3D, 10)
    assert max(abs(w) for w in y[Y_BODY_RATE]) > 0.1        # it did rotate
    assert gps_times == pytest.approx([0.01, 0.2, 0.4, 0.6])   # the first step of each 0.2 s slot


@pytest.mark.parametrize("sensor", ["gyro", "accel"])
def test_imu_white_noise_is_the_density_over_the_root_of_the_period(sensor):
    p = SensorParams()
    gyro = replace(p.gyro, bias_turn_on_rad_s=0.0, bias_random_walk_rad_s2_rthz=0.0,
                   bias_rad_s=(0.01, -0.02, 0.03))
    accel = replace(p.accel, bias_turn_on_m_s2=0.0, bias_random_walk_m_s3_rthz=0.0,
                    bias_m_s2=(0.1, -0.2, 0.3))
    sensors = Sensors(replace(p, gyro=gyro, accel=accel), seed=1, imu_period_s=TS)
    y = signals()
    truth = np.array(y[Y_BODY_RATE] if sensor == "gyro" else y[Y_SPECIFIC_FORCE])
    field = "gyro_frd_rad_s" if sensor == "gyro" else "accel_frd_m_s2"
    samples = np.array([getattr(r, field) for r in run(sensors, 20000, y)]) - truth
    density = gyro.noise_density_rad_s_rthz if sensor == "gyro" else accel.noise_density_m_s2_rthz
    sigma = density / math.sqrt(TS)               # 7.0e-4 rad/s, 9.8e-3 m/s^2
    np.testing.assert_allclose(samples.std(axis=0), sigma, rtol=0.03)
    bias = gyro.bias_rad_s if sensor == "gyro" else accel.bias_m_s2
    np.testing.assert_allclose(samples.mean(axis=0), bias, atol=4 * sigma / math.sqrt(20000))


def test_the_turn_on_bias_is_drawn_per_seed_with_its_sigma():
    p = SensorParams()
    biases = np.array([Sensors(p, seed=s).gyro.bias for s in range(300)])
    assert biases.std() == pytest.approx(p.gyro.bias_turn_on_rad_s, rel=0.1)
    assert abs(biases.mean()) < 4 * p.gyro.bias_turn_on_rad_s / math.sqrt(biases.size)


def test_the_bias_drift_is_a_gauss_markov_process_with_the_random_walk_and_tau():
    """Stationary variance of b[k+1] = phi b[k] + sigma_d w: random_walk^2 tau / 2."""
    p = SensorParams()
    accel = replace(p.accel, noise_density_m_s2_rthz=0.0, bias_turn_on_m_s2=0.0, bias_tau_s=0.5)
    sensors = Sensors(replace(p, accel=accel), seed=2, imu_period_s=TS)
    samples = np.array([r.accel_frd_m_s2 for r in run(sensors, 40000)])[1000:]
    expected = accel.bias_random_walk_m_s3_rthz * math.sqrt(accel.bias_tau_s / 2.0)
    assert samples[:, 0].std() == pytest.approx(expected, rel=0.1)
    lag = round(accel.bias_tau_s / TS)          # correlation e^-1 after tau
    c = np.corrcoef(samples[:-lag, 1], samples[lag:, 1])[0, 1]
    assert c == pytest.approx(math.exp(-1.0), abs=0.1)


def test_gps_rate_latency_and_error_of_a_moving_vehicle():
    sensors = Sensors(SensorParams(), seed=3, imu_period_s=TS)
    velocity = (3.0, -1.0, 0.5)

    def y(t):
        return signals(position=tuple(v * t for v in velocity), velocity=velocity)
    fixes = [r.gps for r in run(sensors, 1000, y) if r.gps is not None]
    assert len(fixes) == 50                                   # 5 Hz over 10 s
    for fix in fixes:
        assert fix.time_s - fix.sample_time_s == pytest.approx(0.110, abs=1e-9)
        assert fix.sample_time_s == pytest.approx(round(fix.sample_time_s / 0.2) * 0.2)
        error = np.subtract(fix.position_ned_m, [v * fix.sample_time_s for v in velocity])
        assert np.abs(error).max() < 1.0      # a slow Gauss-Markov error starting at 0 (tau 1 h)
        assert np.abs(np.subtract(fix.velocity_ned_m_s, velocity)).max() < 0.5
        assert fix.eph_m == pytest.approx(2.5 / 1.1774, rel=1e-3)
        assert fix.epv_m == pytest.approx(2 * fix.eph_m)


def test_gps_position_error_has_the_stated_cep():
    """With a short time constant the stationary error is sampled quickly: its median
    horizontal radius is the CEP, its vertical sigma twice the horizontal sigma."""
    p = SensorParams()
    gps = replace(p.gps, position_tau_s=0.2, latency_s=0.0)
    sensors = Sensors(replace(p, gps=gps), seed=5, imu_period_s=0.2)
    errors = np.array([r.gps.position_ned_m for r in run(sensors, 20000, signals(position=(0, 0, 0)),
                                                          dt=0.2)])
    assert np.median(np.hypot(errors[:, 0], errors[:, 1])) == pytest.approx(gps.cep_m, rel=0.05)
    assert errors[:, 2].std() == pytest.approx(2 * gps.sigma_horizontal_m, rel=0.05)


@pytest.mark.parametrize("satellites,fix_type", [(10, GPS_FIX_3D), (4, GPS_FIX_3D), (3, GPS_FIX_NONE)])
def test_gps_without_four_satellites_has_no_fix(satellites, fix_type):
    p = SensorParams()
    sensors = Sensors(replace(p, gps=replace(p.gps, satellites_used=satellites)))
    fix = next(r.gps for r in run(sensors, 50) if r.gps is not None)
    assert (fix.fix_type, fix.satellites_used) == (fix_type, satellites)
    if fix_type == GPS_FIX_NONE:
        assert fix.eph_m == fix.epv_m == 100.0


def test_the_magnetometer_measures_the_world_magnetic_model_at_home_in_body_axes():
    sensors = Sensors(SensorParams.ideal(), home=HOME)
    n, e, d = sensors.mag.field_ned_gauss
    assert math.sqrt(n * n + e * e + d * d) == pytest.approx(0.483, abs=0.005)    # WMM2025, Zurich
    assert sensors.declination_deg == pytest.approx(3.5, abs=0.3)
    assert math.degrees(math.atan2(d, math.hypot(n, e))) == pytest.approx(63.5, abs=0.3)
    # facing east (yaw 90 deg), the field's east component lies along body x
    mag = run(sensors, 1, signals(euler=(0.0, 0.0, math.pi / 2)))[0].mag_frd_gauss
    assert mag == pytest.approx((e, -n, d), abs=1e-12)
    south = Sensors(SensorParams.ideal(), home=(-33.87, 151.21, 0.0))          # Sydney
    assert south.mag.field_ned_gauss[2] < 0.0 and south.declination_deg > 10.0


def test_the_barometer_reads_isa_pressure_with_noise_and_a_slow_drift():
    sensors = Sensors(SensorParams(), seed=6, home=HOME)
    readings = [r.baro for r in run(sensors, 6000, signals(position=(0, 0, -10.0)))
                if r.baro is not None]
    assert len(readings) == 3000                                     # 50 Hz for 60 s
    true_hPa = isa_baro(498.0)[0]
    error = np.array([b.pressure_hPa for b in readings]) - true_hPa
    assert abs(error.mean()) < 0.06                                  # within the drift's sigma
    assert np.diff(error).std() == pytest.approx(0.012 * math.sqrt(2), rel=0.1)   # white part
    for b in readings[:5]:
        assert b.pressure_alt_m == pytest.approx(isa_altitude_m(b.pressure_hPa))
    assert isa_altitude_m(isa_baro(1234.5)[0]) == pytest.approx(1234.5, abs=1e-6)


def test_sensors_are_deterministic_per_seed_and_independent_of_each_other():
    def readings(seed, gps_failure=FAILURE_OK):
        s = Sensors(SensorParams(), seed=seed)
        s.gps.failure = gps_failure
        return run(s, 300)
    assert readings(7) == readings(7)
    assert readings(7)[10].gyro_frd_rad_s != readings(8)[10].gyro_frd_rad_s
    same_imu = [(r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss, r.baro)
                for r in readings(7, FAILURE_GARBAGE)]
    assert same_imu == [(r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss, r.baro)
                        for r in readings(7)]


# ---- failures ---------------------------------------------------------------------------

def twins(params=SensorParams(), seed=9):
    """Two identical sensor sets: a failure on one is measured against the other."""
    return Sensors(params, seed=seed), Sensors(params, seed=seed)


def moving(t):
    return signals(position=(t, 0.0, -1.0), velocity=(1.0, 0.0, 0.0), rates=(0.1 * t, 0.0, 0.0),
                   euler=(0.0, 0.0, 0.1 * t))


@pytest.mark.parametrize("unit", ["gyro", "accel", "mag", "baro", "gps"])
def test_off_gives_no_data_until_it_is_cleared(unit):
    sensors = Sensors(SensorParams())
    getattr(sensors, unit).failure = FAILURE_OFF
    field = _field(unit)
    assert all(getattr(r, field) is None for r in run(sensors, 100, moving))
    getattr(sensors, unit).failure = FAILURE_OK
    assert any(getattr(r, field) is not None for r in run(sensors, 100, moving, t0=1.0))


@pytest.mark.parametrize("unit", ["gyro", "accel", "mag", "baro", "gps"])
def test_stuck_repeats_the_last_good_value(unit):
    sensors = Sensors(SensorParams())
    field = _field(unit)
    good = [v for v in (_values(unit, getattr(r, field)) for r in run(sensors, 50, moving)) if v]
    getattr(sensors, unit).failure = FAILURE_STUCK
    stuck = [v for v in (_values(unit, getattr(r, field)) for r in run(sensors, 100, moving, t0=0.5))
             if v]
    assert len(stuck) >= 3 and len(set(stuck)) == 1
    if unit != "gps":           # the GPS repeats the fix it took last, still in its latency
        assert stuck[0] == good[-1]


@pytest.mark.parametrize("unit", ["gyro", "accel", "mag", "baro", "gps"])
def test_wrong_applies_the_scale_and_offset_to_what_the_sensor_would_say(unit):
    failed, ok = twins()
    getattr(failed, unit).failure = FAILURE_WRONG
    p = getattr(SensorParams(), unit)
    offset = {"gyro": lambda: p.wrong_offset_rad_s, "accel": lambda: p.wrong_offset_m_s2,
              "mag": lambda: p.wrong_offset_gauss, "baro": lambda: (p.wrong_offset_hPa, 0.0),
              "gps": lambda: (*p.wrong_offset_ned_m, 0.0, 0.0, 0.0)}[unit]()
    field, n = _field(unit), 0
    for a, b in zip(run(failed, 100, moving), run(ok, 100, moving)):
        va, vb = _values(unit, getattr(a, field)), _values(unit, getattr(b, field))
        assert (va is None) == (vb is None)
        if va:
            n += 1
            assert va == pytest.approx([p.wrong_scale * v + o for v, o in zip(vb, offset)], abs=1e-9)
    assert n >= 5


@pytest.mark.parametrize("unit,limit", [("gyro", math.radians(2000)), ("accel", 16 * G),
                                        ("mag", 8.1), ("gps", 1000.0)])
def test_garbage_is_random_over_the_sensor_range(unit, limit):
    failed, ok = twins()
    getattr(failed, unit).failure = FAILURE_GARBAGE
    field = _field(unit)
    values = [_values(unit, getattr(r, field)) for r in run(failed, 200, moving)]
    truth = [_values(unit, getattr(r, field)) for r in run(ok, 200, moving)]
    values = [v[:3] for v in values if v]
    assert len(set(values)) == len(values) >= 10                      # never the same twice
    assert max(abs(c) for v in values for c in v) <= limit
    assert max(abs(c) for v in values for c in v) > 0.5 * limit       # spread over the range
    assert all(v != t[:3] for v, t in zip(values, [t for t in truth if t]))


def test_garbage_pressure_stays_in_the_barometer_range():
    sensors = Sensors(SensorParams())
    sensors.baro.failure = FAILURE_GARBAGE
    pressures = [r.baro.pressure_hPa for r in run(sensors, 400) if r.baro is not None]
    assert 10.0 <= min(pressures) and max(pressures) <= 1200.0 and np.std(pressures) > 100.0


def test_slow_delivers_one_sample_in_slow_factor():
    sensors = Sensors(SensorParams())
    sensors.gyro.failure = sensors.gps.failure = FAILURE_SLOW
    readings = run(sensors, 1000)
    assert sum(r.gyro_frd_rad_s is not None for r in readings) == 200        # 1000 / 5
    assert sum(r.gps is not None for r in readings) == 10                   # 50 / 5


def test_delayed_adds_the_extra_latency():
    failed, ok = twins()
    failed.gps.failure = failed.accel.failure = FAILURE_DELAYED
    a, b = run(failed, 300, moving), run(ok, 300, moving)
    fixes = [r.gps for r in a if r.gps is not None]
    assert fixes and all(f.time_s - f.sample_time_s == pytest.approx(0.61) for f in fixes)
    assert all(r.accel_frd_m_s2 is None for r in a[:50])                  # nothing for 0.5 s
    assert [r.accel_frd_m_s2 for r in a[50:]] == [r.accel_frd_m_s2 for r in b[:250]]


def test_intermittent_drops_about_the_given_share_of_samples():
    p = replace(SensorParams(), failure=FailureEffects(drop_probability=0.3))
    sensors = Sensors(p)
    sensors.gyro.failure = FAILURE_INTERMITTENT
    delivered = sum(r.gyro_frd_rad_s is not None for r in run(sensors, 4000))
    assert delivered == pytest.approx(0.7 * 4000, abs=4 * math.sqrt(4000 * 0.21))


@pytest.mark.parametrize("bad", [-1, 8, 2.5, True, "stuck"])
def test_an_unknown_failure_type_is_refused(bad):
    sensors = Sensors(SensorParams())
    with pytest.raises(ValueError, match="FAILURE_TYPE"):
        sensors.mag.failure = bad
    assert sensors.mag.failure == FAILURE_OK


@pytest.mark.parametrize("bad", [dict(slow_factor=0), dict(slow_factor=2.5), dict(delayed_s=-1.0),
                                 dict(drop_probability=1.5)])
def test_failure_magnitudes_are_checked(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        FailureEffects(**bad)


def test_sensors_are_found_by_failure_unit():
    from pymavlink.dialects.v20 import common as mavlink
    sensors = Sensors(SensorParams())
    assert sensors.by_unit[mavlink.FAILURE_UNIT_SENSOR_GYRO] is sensors.gyro
    assert sensors.by_unit[mavlink.FAILURE_UNIT_SENSOR_GPS] is sensors.gps
    assert len(sensors.by_unit) == 5


def _field(unit):
    return {"gyro": "gyro_frd_rad_s", "accel": "accel_frd_m_s2", "mag": "mag_frd_gauss",
            "baro": "baro", "gps": "gps"}[unit]


def _values(unit, reading):
    """A reading as the tuple of floats the failure acts on (None stays None)."""
    if reading is None:
        return None
    if unit == "baro":
        return (reading.pressure_hPa, reading.temperature_degC)
    if unit == "gps":
        return (*reading.position_ned_m, *reading.velocity_ned_m_s)
    return tuple(reading)

