"""The ground-truth state source: the simulator's state message -> state flown + validity."""

import math

import numpy as np
import pytest

from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import euler_to_quaternion, ned_to_geodetic
from autopilot.state_source import ALL_VALID, GroundTruthSource, Validity
from mavkit.geo import PX4_SITL_HOME

HOME = PX4_SITL_HOME
NAN = math.nan


def odometry(**overrides):
    q = euler_to_quaternion(0.1, -0.2, 0.3)
    fields = dict(time_usec=20000, frame_id=mav.MAV_FRAME_LOCAL_NED, child_frame_id=mav.MAV_FRAME_LOCAL_NED,
                  x=1.0, y=2.0, z=-3.0, q=list(q), vx=0.5, vy=-0.5, vz=0.1, rollspeed=0.01,
                  pitchspeed=0.02, yawspeed=0.03, pose_covariance=[NAN] * 21,
                  velocity_covariance=[NAN] * 21)
    fields.update(overrides)
    return mav.MAVLink_odometry_message(**fields)


def test_odometry_becomes_the_vehicle_state_all_valid():
    e = GroundTruthSource().from_odometry(odometry())
    s = e.state
    np.testing.assert_allclose(s.zeta_ned_m, [1, 2, -3])
    np.testing.assert_allclose(s.v_I_ned_m_s, [0.5, -0.5, 0.1])
    np.testing.assert_allclose(s.eta_rad, [0.1, -0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(s.w_frd_rad_s, [0.01, 0.02, 0.03])
    assert e.valid is ALL_VALID and e.valid.all


def test_gps_off_fields_are_invalid_and_hold_their_last_value():
    src = GroundTruthSource()
    src.from_odometry(odometry())
    e = src.from_odometry(odometry(x=NAN, y=NAN, vx=NAN, vy=NAN, z=-4.0, vz=0.2))
    assert e.valid == Validity(attitude=True, horizontal_velocity=False, horizontal_position=False,
                               vertical=True)
    np.testing.assert_allclose(e.state.zeta_ned_m, [1.0, 2.0, -4.0])        # x, y held; z new
    np.testing.assert_allclose(e.state.v_I_ned_m_s, [0.5, -0.5, 0.2])
    assert not e.valid.all


def test_gps_and_baro_off_invalidate_the_vertical_too_and_recover():
    src = GroundTruthSource()
    src.from_odometry(odometry())
    e = src.from_odometry(odometry(x=NAN, y=NAN, z=NAN, vx=NAN, vy=NAN, vz=NAN))
    assert not (e.valid.horizontal_position or e.valid.horizontal_velocity or e.valid.vertical)
    assert e.valid.attitude
    np.testing.assert_allclose(e.state.zeta_ned_m, [1.0, 2.0, -3.0])
    e = src.from_odometry(odometry(x=5.0))
    assert e.valid is ALL_VALID and e.state.zeta_ned_m[0] == 5.0


@pytest.mark.parametrize("bad", [dict(rollspeed=NAN), dict(q=[NAN] * 4), dict(q=[2.0, 0.0, 0.0, 0.0]),
                                 dict(yawspeed=math.inf)])
def test_gyro_off_invalidates_the_attitude_and_holds_it(bad):
    src = GroundTruthSource()
    src.from_odometry(odometry())
    e = src.from_odometry(odometry(**bad))
    assert not e.valid.attitude and e.valid.horizontal_position and e.valid.vertical
    np.testing.assert_allclose(e.state.eta_rad, [0.1, -0.2, 0.3], atol=1e-12)
    np.testing.assert_allclose(e.state.w_frd_rad_s, [0.01, 0.02, 0.03])


def test_a_first_sample_without_a_valid_group_flies_zeros_there():
    e = GroundTruthSource().from_odometry(odometry(x=NAN, y=NAN))
    assert not e.valid.horizontal_position
    np.testing.assert_allclose(e.state.zeta_ned_m, [0.0, 0.0, -3.0])


def test_hil_state_quaternion_becomes_the_vehicle_state_within_its_quantisation():
    lat, lon, alt = ned_to_geodetic(3.0, -4.0, -10.0, HOME)
    q = euler_to_quaternion(0.0, 0.1, -1.0)
    msg = mav.MAVLink_hil_state_quaternion_message(0, list(q), 0.0, 0.0, 0.0, round(lat * 1e7), round(lon * 1e7),
                                                   round(alt * 1000), 120, -30, 5, 0, 0, 0, 0, 0)
    src = GroundTruthSource()
    e = src.from_hil_state_quaternion(msg, HOME)
    np.testing.assert_allclose(e.state.zeta_ned_m, [3.0, -4.0, -10.0], atol=0.011)   # degE7 ~ 1.1 cm
    np.testing.assert_allclose(e.state.v_I_ned_m_s, [1.2, -0.3, 0.05])
    assert e.valid is ALL_VALID
    msg.attitude_quaternion = [NAN] * 4
    e = src.from_hil_state_quaternion(msg, HOME)
    assert not e.valid.attitude
    np.testing.assert_allclose(e.state.eta_rad, [0.0, 0.1, -1.0], atol=1e-9)
