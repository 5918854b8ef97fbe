"""Navigator behaviours against the kinematic vehicle: modes, commands, auto-disarm."""

import math

import numpy as np
import pytest

from autopilot.core import PositionSetpoint
from autopilot.navigator import (FlightMode, LandedState, LandedStateChanged, ModeChanged,
                                 NavigatorConfig, StatusText)
from autopilot.navigator.tasks import LAND_PUSH_M

from .kinematic import KinematicFlight


def airborne(alt_m=2.5, **config) -> KinematicFlight:
    f = KinematicFlight(NavigatorConfig(**config))
    f.arm()
    assert f.nav.takeoff(alt_m) is None
    assert f.run(20.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    f.run(2.0)
    f.take_events()
    return f


def modes(events):
    return [e.mode for e in events if isinstance(e, ModeChanged)]


def test_starts_in_hold_on_the_ground_and_stays_there_armed():
    f = KinematicFlight()
    f.arm()
    f.run(3.0)
    assert f.nav.mode is FlightMode.HOLD
    assert f.nav.landed_state is LandedState.ON_GROUND
    assert f.out.setpoint.zeta_s_ned_m[2] == pytest.approx(LAND_PUSH_M)   # pressed onto the ground
    np.testing.assert_allclose(f.position, 0.0)


def test_takeoff_climbs_vertically_at_the_takeoff_speed_then_holds_at_the_takeoff_point():
    f = KinematicFlight(position=(3.0, -2.0, 0.0))
    f.arm()
    assert f.nav.takeoff() is None
    assert f.nav.mode is FlightMode.TAKEOFF
    downs = []
    f.run(1.0, until=lambda f: downs.append(f.out.setpoint.zeta_s_ned_m[2]) and False)
    assert np.diff(downs[1:]).mean() == pytest.approx(-1.5 * f.dt_s, rel=1e-6)   # MPC_TKO_SPEED ramp
    assert f.nav.landed_state is LandedState.TAKEOFF
    assert f.run(10.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    f.run(3.0)
    np.testing.assert_allclose(f.position, [3.0, -2.0, -2.5], atol=0.01)
    assert modes(f.events) == [FlightMode.TAKEOFF, FlightMode.HOLD]
    states = [e.landed_state for e in f.of_type(LandedStateChanged)]
    assert states == [LandedState.TAKEOFF, LandedState.IN_AIR]


def test_takeoff_altitude_nan_means_mis_takeoff_alt_and_explicit_altitudes_are_relative_to_home():
    f = airborne(alt_m=math.nan, takeoff_alt_m=4.0)
    assert f.position[2] == pytest.approx(-4.0, abs=0.01)
    f = airborne(alt_m=7.0)
    assert f.position[2] == pytest.approx(-7.0, abs=0.01)


def test_takeoff_while_disarmed_is_accepted_and_climbs_once_armed():
    f = KinematicFlight()
    f.step()
    assert f.nav.takeoff(3.0) is None            # QGC: NAV_TAKEOFF, then ARM once accepted
    f.run(2.0)
    np.testing.assert_allclose(f.position, 0.0)
    f.armed = True
    assert f.run(10.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    assert f.position[2] == pytest.approx(-3.0, abs=0.8)


def test_takeoff_already_higher_holds_where_it_is():
    f = airborne(alt_m=6.0)
    assert f.nav.takeoff(3.0) is None
    f.run(2.0)
    assert f.nav.mode is FlightMode.HOLD
    assert f.position[2] == pytest.approx(-6.0, abs=0.01)
    assert any("Already higher" in e.text for e in f.of_type(StatusText))


def test_takeoff_denies_a_bad_altitude():
    f = KinematicFlight()
    assert f.nav.takeoff(-3.0) is not None
    assert f.nav.takeoff(math.inf) is not None
    assert f.nav.mode is FlightMode.HOLD


def test_hold_is_accepted_in_every_state_and_stops_a_takeoff():
    f = KinematicFlight()
    assert f.nav.hold() is None                  # disarmed, on the ground
    f.arm()
    assert f.nav.set_mode(FlightMode.HOLD) is None
    f.nav.takeoff(10.0)
    f.run(3.0)
    assert f.nav.hold() is None
    height = -f.position[2]
    f.run(3.0)
    assert f.nav.mode is FlightMode.HOLD
    assert -f.position[2] == pytest.approx(height, abs=0.5)
    assert f.nav.landed_state is LandedState.IN_AIR


def test_same_mode_again_is_accepted_and_changes_nothing():
    f = airborne()
    assert f.nav.reposition(5.0, 0.0, -2.5) is None
    f.run(1.0)
    assert f.nav.set_mode(FlightMode.HOLD) is None   # MAVSDK's goto sends HOLD only if not HOLD
    f.run(5.0)
    assert f.position[0] == pytest.approx(5.0, abs=0.01)
    assert modes(f.events) == []


def test_reposition_flies_there_in_hold_with_yaw_and_nan_keeps_components():
    f = airborne()
    assert f.nav.reposition(10.0, 5.0, -6.0, math.pi / 2) is None
    f.run(15.0)
    np.testing.assert_allclose(f.position, [10.0, 5.0, -6.0], atol=0.01)
    assert f.vehicle.psi == pytest.approx(math.pi / 2, abs=0.01)
    assert f.nav.mode is FlightMode.HOLD
    assert f.nav.reposition(math.nan, math.nan, -3.0, None) is None        # QGC "change altitude"
    f.run(10.0)
    np.testing.assert_allclose(f.position, [10.0, 5.0, -3.0], atol=0.01)
    assert f.vehicle.psi == pytest.approx(math.pi / 2, abs=0.01)          # yaw kept


def test_reposition_during_takeoff_from_the_ground_climbs_vertically_first():
    f = KinematicFlight()
    f.arm()
    f.nav.takeoff()
    f.step()
    assert f.nav.reposition(20.0, 0.0, -10.0) is None                     # goto.py, during TAKEOFF
    assert f.nav.mode is FlightMode.HOLD
    f.run(4.0)
    assert abs(f.position[0]) < 0.01 and f.position[2] < -4.0              # straight up
    f.run(20.0)
    np.testing.assert_allclose(f.position, [20.0, 0.0, -10.0], atol=0.01)


def test_reposition_denied_when_disarmed():
    f = KinematicFlight()
    f.step()
    assert f.nav.reposition(1.0, 1.0, -1.0) is not None


def test_land_descends_at_land_speed_then_disarms_after_com_disarm_land():
    f = airborne(alt_m=3.0)
    assert f.nav.land() is None
    assert f.nav.mode is FlightMode.LAND
    f.run(1.0)
    assert f.nav.landed_state is LandedState.LANDING
    assert f.vehicle.v[2] == pytest.approx(0.7, abs=0.05)                  # MPC_LAND_SPEED
    assert f.run(20.0, until=lambda f: f.nav.landed_state is LandedState.ON_GROUND)
    touchdown_s = f.t_s
    assert f.run(5.0, until=lambda f: not f.armed)
    assert f.disarmed_at_s - touchdown_s == pytest.approx(2.0, abs=0.05)   # COM_DISARM_LAND
    np.testing.assert_allclose(f.position[:2], 0.0, atol=0.01)


def test_landing_from_high_up_descends_faster_above_mpc_land_alt1():
    f = airborne(alt_m=15.0)
    f.nav.land()
    f.run(3.0)
    assert f.vehicle.v[2] == pytest.approx(1.5, abs=0.05)                  # MPC_Z_VEL_MAX_DN (PX4: 1.5)
    f.run(6.0)                                                             # between ALT1 and ALT2
    assert 0.7 < f.vehicle.v[2] < 1.0


def test_preflight_auto_disarm_after_com_disarm_prflt():
    f = KinematicFlight(NavigatorConfig(disarm_preflight_s=3.0))
    f.arm()
    armed_s = f.t_s
    assert f.run(10.0, until=lambda f: not f.armed)
    assert f.disarmed_at_s - armed_s == pytest.approx(3.0, abs=0.05)
    assert any("preflight" in e.text for e in f.of_type(StatusText))


def test_negative_disarm_times_never_disarm():
    f = KinematicFlight(NavigatorConfig(disarm_preflight_s=-1.0))
    f.arm()
    f.run(15.0)
    assert f.armed


def test_rtl_climbs_to_return_altitude_flies_home_lands_and_disarms():
    f = airborne(alt_m=5.0, rtl_return_alt_m=12.0)
    f.nav.reposition(20.0, 0.0, -5.0)
    f.run(15.0)
    assert f.nav.return_to_launch() is None
    track = []
    assert f.run(80.0, until=lambda f: track.append(f.position.copy()) or not f.armed)
    track = np.array(track)
    top = np.argmin(track[:, 2])
    assert track[top, 2] == pytest.approx(-12.0, abs=0.1)
    climb = track[:np.argmax(track[:, 2] < -12.0 + 0.8)]                 # to NAV_MC_ALT_RAD
    assert np.ptp(climb[:, 0]) < 0.01                                     # climbed in place first
    np.testing.assert_allclose(f.position, 0.0, atol=0.01)
    assert f.nav.mode is FlightMode.RETURN


def test_rtl_above_the_return_altitude_keeps_its_altitude():
    f = airborne(alt_m=15.0, rtl_return_alt_m=10.0)
    f.nav.reposition(10.0, 0.0, -15.0)
    f.run(10.0)
    f.nav.return_to_launch()
    assert f.run(8.0, until=lambda f: f.position[0] < 1.0)
    assert f.position[2] == pytest.approx(-15.0, abs=0.2)


def test_rtl_on_the_ground_stays_landed():
    f = KinematicFlight()
    f.arm()
    f.nav.return_to_launch()
    f.run(3.0)
    np.testing.assert_allclose(f.position, 0.0)


def test_set_home_moves_the_return_point():
    f = airborne(rtl_return_alt_m=5.0)
    lat, lon, alt = f.nav.home.origin
    assert f.nav.set_home(lat + math.degrees(10.0 / 6378137.0), lon, alt) is None
    np.testing.assert_allclose(f.nav.home.ned_m, [10.0, 0.0, 0.0], atol=1e-6)
    assert f.nav.home.geodetic == pytest.approx((lat + math.degrees(10.0 / 6378137.0), lon, alt))
    f.nav.return_to_launch()
    f.run(40.0, until=lambda f: not f.armed)
    np.testing.assert_allclose(f.position, [10.0, 0.0, 0.0], atol=0.01)


def test_set_yaw_turns_and_is_kept():
    f = airborne()
    assert f.nav.set_yaw(-2.0) is None
    f.run(5.0)
    assert f.vehicle.psi == pytest.approx(-2.0, abs=0.01)
    assert f.nav.set_yaw(math.nan) is not None


def test_set_yaw_denied_on_the_ground():
    f = KinematicFlight()
    f.arm()
    f.run(2.0)
    assert f.nav.set_yaw(1.0) is not None


def test_speed_limit_is_cruise_speed_until_do_change_speed():
    f = airborne()
    assert f.out.speed_limit_m_s == 5.0                                    # MPC_XY_CRUISE
    assert f.nav.set_speed(2.0) is None
    f.step()
    assert f.out.speed_limit_m_s == 2.0
    assert f.nav.set_speed(-1.0) is None and f.nav.speed_limit_m_s == 2.0   # -1: no change
    assert f.nav.set_speed(50.0) is None and f.nav.speed_limit_m_s == 12.0  # MPC_XY_VEL_MAX
    assert f.nav.set_speed(-2.0) is None and f.nav.speed_limit_m_s == 5.0   # -2: default
    assert f.nav.set_speed(0.0) is not None


def test_disarmed_output_is_the_vehicle_pose():
    f = KinematicFlight(position=(1.0, 2.0, 0.0), yaw_rad=0.5)
    f.step()
    assert isinstance(f.out.setpoint, PositionSetpoint)
    np.testing.assert_allclose(f.out.setpoint.zeta_s_ned_m, [1.0, 2.0, 0.0])
    assert f.out.setpoint.psi_s_rad == 0.5
    assert not f.out.disarm
