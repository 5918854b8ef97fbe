"""mavkit.failures (the modelled failures, the --fail form) and mavkit.sim_params (SIM_*)."""

from __future__ import annotations

import math

import pytest
from pymavlink.dialects.v20 import common

from mavkit import failures as f
from mavkit import sim_params as sp


def test_names_and_numbers_are_common_xml_s():
    for value, name in f.UNIT_NAMES.items():
        assert value in (getattr(common, f"FAILURE_UNIT_SENSOR_{name.upper()}", None),
                         getattr(common, f"FAILURE_UNIT_SYSTEM_{name.upper()}", None))
    assert {v: getattr(common, f"FAILURE_TYPE_{n.upper()}") for v, n in f.TYPE_NAMES.items()} == \
        {v: v for v in range(8)}
    assert (f.GYRO, f.ACCEL, f.MAG, f.BARO, f.GPS, f.BATTERY, f.MOTOR) == (0, 1, 2, 3, 4, 100, 101)
    assert f.UNIT_NAMES[105] == "mavlink_signal" and f.TYPE_NAMES[7] == "intermittent"


def test_the_table_of_what_the_simulator_models():
    assert set(f.SIMULATED) == {0, 1, 2, 3, 4, 100, 101}
    assert all(f.SIMULATED[u] == set(range(8)) for u in f.SENSORS)
    assert f.SIMULATED[f.MOTOR] == f.SIMULATED[f.BATTERY] == {f.OK, f.OFF, f.WRONG}
    assert f.simulated(f.MOTOR, f.OFF, 4) and not f.simulated(f.MOTOR, f.OFF, 5)
    assert not f.simulated(f.MOTOR, f.STUCK) and not f.simulated(f.GPS, f.OFF, 2)
    assert not f.simulated(common.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, f.OFF)
    assert not f.simulated(f.GPS, 8) and not f.simulated(999, f.OFF)


@pytest.mark.parametrize("text, spec", [
    ("motor:1:off@30", (101, 1, 1, 30.0)),
    ("gps:0:off@12.5", (4, 0, 1, 12.5)),
    ("battery:0:wrong@60", (100, 0, 4, 60.0)),
    ("GYRO:1:Garbage", (0, 1, 3, 0.0)),
    ("101:4:4@0", (101, 4, 4, 0.0)),
    ("baro:0:delayed@1e1", (3, 0, 6, 10.0)),
])
def test_parse_failure(text, spec):
    parsed = f.parse_failure(text)
    assert parsed == spec
    assert f.parse_failure(str(parsed)) == parsed


@pytest.mark.parametrize("text, words", [
    ("motor:1", "expected UNIT:INSTANCE:TYPE"),
    ("motor:1:off@", "expected UNIT:INSTANCE:TYPE"),
    ("engine:1:off", "unknown failure unit 'engine'"),
    ("motor:1:broken", "unknown failure type 'broken'"),
    ("rc_signal:0:off", "does not model rc_signal failures"),
    ("motor:1:stuck", "does not model motor stuck (it models ok, off, wrong)"),
    ("motor:5:off", "motor instance must be 0 (all) to 4, got '5'"),
    ("gps:x:off", "gps instance must be 0 (all) to 1"),
    ("gps:0:off@-1", "time must be a number of seconds >= 0, got '-1'"),
    ("gps:0:off@inf", "time must be"),
])
def test_parse_failure_names_what_is_wrong_in_one_line(text, words):
    with pytest.raises(ValueError) as error:
        f.parse_failure(text)
    assert words in str(error.value) and "\n" not in str(error.value)


def test_sim_params_are_px4_s():
    assert [(p.name, p.default, p.min, p.max) for p in sp.SIM_PARAMS] == [
        ("SIM_BAT_ENABLE", 1, 0, 1), ("SIM_BAT_DRAIN", 60.0, 1.0, 86400.0),
        ("SIM_BAT_MIN_PCT", 50.0, 0.0, 100.0), ("SIM_GPS_USED", 10, 0, 50)]
    assert all(len(p.name) <= 16 for p in sp.SIM_PARAMS)


@pytest.mark.parametrize("text, expected", [
    ("SIM_BAT_DRAIN=120", ("SIM_BAT_DRAIN", 120.0)), ("sim_gps_used=3", ("SIM_GPS_USED", 3)),
    ("SIM_BAT_MIN_PCT = 0", ("SIM_BAT_MIN_PCT", 0.0))])
def test_parse_assignment(text, expected):
    assert sp.parse_assignment(text) == expected
    assert type(sp.parse_assignment(text)[1]) is type(expected[1])


@pytest.mark.parametrize("text, words", [
    ("SIM_BAT_DRAIN", "expected NAME=VALUE"), ("SIM_NOPE=1", "unknown simulator parameter"),
    ("SIM_BAT_DRAIN=fast", "expected a number"), ("SIM_BAT_DRAIN=0.5", "outside [1, 86400] s"),
    ("SIM_GPS_USED=3.5", "expected an integer"), ("SIM_BAT_MIN_PCT=nan", "not a finite")])
def test_bad_assignments_say_why(text, words):
    with pytest.raises(ValueError) as error:
        sp.parse_assignment(text)
    assert words in str(error.value)


def test_int32_parameters_travel_bytewise_as_px4():
    gps = sp.BY_NAME["SIM_GPS_USED"]
    wire = sp.encode(gps, 7)
    assert wire != 7.0 and sp.float_to_int32(wire) == 7
    assert sp.decode(gps, wire, common.MAV_PARAM_TYPE_INT32) == 7
    assert sp.decode(gps, 7.0, common.MAV_PARAM_TYPE_REAL32) == 7          # C cast also taken
    drain = sp.BY_NAME["SIM_BAT_DRAIN"]
    assert sp.encode(drain, 30.0) == 30.0
    assert sp.decode(drain, 30.0, common.MAV_PARAM_TYPE_REAL32) == 30.0
    for bad in ((drain, 30.0, common.MAV_PARAM_TYPE_INT32), (gps, 60.0, common.MAV_PARAM_TYPE_REAL32),
                (gps, math.nan, common.MAV_PARAM_TYPE_REAL32), (gps, 3.0, common.MAV_PARAM_TYPE_UINT8)):
        with pytest.raises(ValueError):
            sp.decode(*bad)
