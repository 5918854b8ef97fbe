"""Pure MAVLink <-> core translations."""

import math

import numpy as np
import pytest

from autopilot.core import Loop, SectorReport, Status
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import (actuator_controls, euler_to_quaternion, geodetic_to_ned,
                                         ned_to_geodetic, quaternion_to_euler, sector_mirror,
                                         sector_status_fields, state_from_hil_state_quaternion,
                                         state_from_odometry)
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


def odometry(**overrides):
    q = euler_to_quaternion(0.1, -0.2, 0.3)
    fields = dict(time_usec=20000, frame_id=mav.MAV_FRAME_LOCAL_NED, child_frame_id=mav.MAV_FRAME_LOCAL_NED,
                  x=1.0, y=2.0, z=-3.0, q=list(q), vx=0.5, vy=-0.5, vz=0.1, rollspeed=0.01,
                  pitchspeed=0.02, yawspeed=0.03, pose_covariance=[math.nan] * 21,
                  velocity_covariance=[math.nan] * 21)
    fields.update(overrides)
    return mav.MAVLink_odometry_message(**fields)


def test_odometry_becomes_the_vehicle_state():
    s = state_from_odometry(odometry())
    np.testing.assert_allclose(s.zeta_ned_m, [1, 2, -3])
    np.testing.assert_allclose(s.v_I_ned_m_s, [0.5, -0.5, 0.1])
    np.testing.assert_allclose(s.eta_rad, [0.1, -0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(s.w_frd_rad_s, [0.01, 0.02, 0.03])


@pytest.mark.parametrize("bad", [dict(x=math.nan), dict(vz=math.inf), dict(q=[2.0, 0.0, 0.0, 0.0])])
def test_unusable_odometry_is_refused(bad):
    assert state_from_odometry(odometry(**bad)) is None


def test_hil_state_quaternion_becomes_the_vehicle_state_within_its_quantisation():
    lat, lon, alt = ned_to_geodetic(3.0, -4.0, -10.0, HOME)
    q = euler_to_quaternion(0.0, 0.1, -1.0)
    msg = mav.MAVLink_hil_state_quaternion_message(0, list(q), 0.0, 0.0, 0.0, round(lat * 1e7), round(lon * 1e7),
                                                   round(alt * 1000), 120, -30, 5, 0, 0, 0, 0, 0)
    s = state_from_hil_state_quaternion(msg, HOME)
    np.testing.assert_allclose(s.zeta_ned_m, [3.0, -4.0, -10.0], atol=0.011)   # degE7 ~ 1.1 cm
    np.testing.assert_allclose(s.v_I_ned_m_s, [1.2, -0.3, 0.05])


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
