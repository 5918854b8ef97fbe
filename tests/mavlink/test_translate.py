"""Pure MAVLink <-> core translations."""

import math

import numpy as np
import pytest

from autopilot.core import Loop, SectorReport, Status
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import (actuator_controls, battery_reading, euler_to_quaternion,
                                         geodetic_to_ned, ned_to_geodetic, quaternion_to_euler,
                                         sector_mirror, sector_status_fields)
from mavkit.geo import PX4_SITL_HOME

HOME = PX4_SITL_HOME


@pytest.mark.parametrize("euler", [(0.0, 0.0, 0.0), (0.3, -0.2, 2.5), (-0.7, 0.6, -3.0), (0.1, 1.2, 0.4)])
def test_quaternion_euler_round_trip(euler):
    q = euler_to_quaternion(*euler)
    assert sum(c * c for c in q) == pytest.approx(1.0)
    np.testing.assert_allclose(quaternion_to_euler(*q), euler, atol=1e-12)


def test_geodetic_round_trip_and_scale():
    lat, lon, alt = ned_to_geodetic(100.0, -50.0, -20.0, HOME)
    assert alt == pytest.approx(508.0)
    assert (lat - HOME[0]) * 111_319.5 == pytest.approx(100.0, rel=1e-3)
    np.testing.assert_allclose(geodetic_to_ned(lat, lon, alt, HOME), (100.0, -50.0, -20.0), atol=1e-6)


def test_the_simulators_battery_status_becomes_a_reading_with_unknowns_as_none():
    cells = [15_200] + [65535] * 9
    r = battery_reading(mav.MAVLink_battery_status_message(0, 0, 1, 32767, cells, 850, 120, -1, 42, 0, 0))
    assert (r.voltage_V, r.current_A, r.consumed_mAh, r.remaining) == pytest.approx((15.2, 8.5, 120.0, 0.42))
    r = battery_reading(mav.MAVLink_battery_status_message(0, 0, 1, 32767, [65535] * 10, -1, -1, -1, -1, 0, 0))
    assert r == (None, None, None, None)


def test_actuator_controls_are_normalised_and_clamped():
    c = actuator_controls(np.array([0.0, 4.9, 9.8, 12.0]), 9.8)
    assert c[:4] == [0.0, 0.5, 1.0, 1.0] and c[4:] == [0.0] * 12
    assert actuator_controls(None, 9.8) == [0.0] * 16


def test_sector_report_maps_to_the_dialect_and_the_mirror():
    r = SectorReport(Loop.POSITION, 1.5, -0.6, 1 / 0.6, 0.9, 12.0, None, Status.SATISFIED)
    f = sector_status_fields(r)
    assert f["loop"] == 3 and f["status"] == 1 and f["a"] == -0.6 and math.isnan(f["a_windowed"])
    names = dict(sector_mirror(r))
    assert names == {"SEC_A_ZETA": -0.6, "SEC_M_ZETA": 0.9, "SEC_S_ZETA": 1.0}
    assert all(len(n) <= 10 for n in names)
