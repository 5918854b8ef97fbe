"""The navigator flying the real FlightController against the real simulator, from the ground.

STARMAC (the default airframe) with the paper's gains: its vertical loop is
underdamped (m s^2 + k_vI s + k_vI k_zeta, damping ratio ~0.3), so altitudes
settle slowly; the tolerances below are NAV_MC_ALT_RAD where the navigator
itself accepts, tighter after settling.
"""

import math

import numpy as np
import pytest

from autopilot.navigator import (FlightMode, LandedState, LandedStateChanged, MissionItemReached,
                                 MissionState, ModeChanged, NavigatorConfig, OffboardSetpoint)
from autopilot.navigator import mission_items as mi
from autopilot.navigator import offboard as ob

from .closed_loop import SimFlight
from .test_mission import global_item


def landed_states(f):
    return [e.landed_state for e in f.of_type(LandedStateChanged)]


def flying(alt_m=None, **config) -> SimFlight:
    f = SimFlight(config=NavigatorConfig(**config))
    f.run(0.5)
    f.arm()
    assert f.nav.takeoff(alt_m) is None
    assert f.run(20.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    return f


def test_takeoff_to_mis_takeoff_alt_and_hold():
    f = flying()
    f.run(15.0)
    np.testing.assert_allclose(f.position, [0.0, 0.0, -2.5], atol=0.1)
    assert np.linalg.norm(f.state().v_I_ned_m_s) < 0.1
    assert [e.mode for e in f.of_type(ModeChanged)] == [FlightMode.TAKEOFF, FlightMode.HOLD]
    assert landed_states(f) == [LandedState.TAKEOFF, LandedState.IN_AIR]


def test_reposition_with_yaw():
    f = flying(alt_m=5.0)
    assert f.nav.reposition(10.0, -5.0, -6.0, math.radians(90.0)) is None
    f.run(25.0)
    np.testing.assert_allclose(f.position, [10.0, -5.0, -6.0], atol=0.15)
    assert f.state().eta_rad[2] == pytest.approx(math.pi / 2, abs=0.02)
    assert f.nav.mode is FlightMode.HOLD


def test_land_touchdown_and_auto_disarm():
    f = flying(alt_m=4.0)
    f.run(5.0)
    assert f.nav.land() is None
    assert f.run(30.0, until=lambda f: f.nav.landed_state is LandedState.ON_GROUND)
    touchdown_s = f.t_s
    assert f.sim.landed
    assert f.run(5.0, until=lambda f: not f.armed)
    assert f.disarmed_at_s - touchdown_s == pytest.approx(2.0, abs=0.05)      # COM_DISARM_LAND
    assert landed_states(f)[-2:] == [LandedState.LANDING, LandedState.ON_GROUND]
    np.testing.assert_allclose(f.position, 0.0, atol=0.05)


def test_rtl_from_20_m_climbs_flies_home_lands_and_disarms():
    f = flying(alt_m=5.0)
    f.nav.reposition(20.0, 0.0, -5.0)
    f.run(20.0)
    assert f.nav.return_to_launch() is None
    north, heights = [], []
    assert f.run(120.0, until=lambda f: north.append(f.position[0]) or heights.append(-f.position[2])
                 or not f.armed)
    north, heights = np.array(north), np.array(heights)
    at_alt = np.argmax(heights > 30.0 - 0.8)                  # RTL_RETURN_ALT reached ...
    assert north[at_alt] > 19.0                               # ... above where RTL started
    assert np.all(heights[np.abs(north) < 18.0][:10] > 28.0)  # flew home at that altitude
    np.testing.assert_allclose(f.position, 0.0, atol=0.1)
    assert f.nav.mode is FlightMode.RETURN and f.sim.landed


def test_four_item_mission_from_the_ground():
    f = SimFlight()
    items = [global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 5.0),
             global_item(1, mi.NAV_WAYPOINT, 15.0, 0.0, 5.0, p1=2.0, p2=1.0),
             global_item(2, mi.NAV_LOITER_TIME, 15.0, 10.0, 5.0, p1=3.0),
             global_item(3, mi.NAV_LAND, 15.0, 10.0, 0.0)]
    assert f.nav.set_mission(items) is None
    f.run(0.5)
    f.arm()
    assert f.nav.start_mission() is None
    assert f.run(150.0, until=lambda f: not f.armed)
    assert [e.seq for e in f.of_type(MissionItemReached)] == [0, 1, 2, 3]
    assert f.nav.mission_state is MissionState.COMPLETE
    assert f.max_height_m > 5.0 - 0.8
    np.testing.assert_allclose(f.position, [15.0, 10.0, 0.0], atol=0.3)


def stream(f, seconds, sp):
    for _ in range(int(round(seconds / f.Ts_s))):
        if round(f.t_s / f.Ts_s) % max(1, round(0.05 / f.Ts_s)) == 0:       # 20 Hz
            assert f.nav.offboard_setpoint(f.t_s, sp) is None
        f.step()


def offboard_from_the_ground(first: OffboardSetpoint) -> SimFlight:
    f = SimFlight()
    f.run(0.5)
    f.arm()
    f.nav.offboard_setpoint(f.t_s, first)
    assert f.nav.start_offboard() is None
    stream(f, 1.0, first)
    return f


def test_offboard_position_ned_from_the_ground():
    f = offboard_from_the_ground(OffboardSetpoint((0.0, 0.0, 0.0), yaw_rad=0.0))
    stream(f, 15.0, OffboardSetpoint((0.0, 0.0, -5.0), yaw_rad=0.0))
    stream(f, 15.0, OffboardSetpoint((5.0, 5.0, -5.0), yaw_rad=math.radians(90.0)))
    np.testing.assert_allclose(f.position, [5.0, 5.0, -5.0], atol=0.2)
    assert f.state().eta_rad[2] == pytest.approx(math.pi / 2, abs=0.03)
    assert f.nav.mode is FlightMode.OFFBOARD


def test_offboard_velocity_ned_and_body_from_the_ground():
    f = offboard_from_the_ground(OffboardSetpoint(velocity_ned_m_s=(0.0, 0.0, 0.0), yaw_rad=0.0))
    stream(f, 5.0, OffboardSetpoint(velocity_ned_m_s=(0.0, 0.0, -1.0), yaw_rad=0.0))
    assert f.position[2] < -3.0
    stream(f, 6.0, OffboardSetpoint(velocity_ned_m_s=(0.0, 0.0, 0.0), yaw_rate_rad_s=0.25,
                                    frame=ob.FRAME_BODY_NED))
    psi = float(f.state().eta_rad[2])
    assert psi == pytest.approx(1.5, abs=0.3)
    stream(f, 6.0, OffboardSetpoint(velocity_ned_m_s=(1.0, 0.0, 0.0), yaw_rate_rad_s=0.0,
                                    frame=ob.FRAME_BODY_NED))
    v = f.state().v_I_ned_m_s
    assert np.hypot(v[0], v[1]) == pytest.approx(1.0, abs=0.15)
    assert math.atan2(v[1], v[0]) == pytest.approx(float(f.state().eta_rad[2]), abs=0.1)


def test_offboard_setpoints_stopping_keep_the_last_one_until_the_commander_acts():
    """Offboard loss is the commander's (COM_OBL_RC_ACT): the navigator reports the setpoints
    stale after COM_OF_LOSS_T and meanwhile flies the last one."""
    f = offboard_from_the_ground(OffboardSetpoint((0.0, 0.0, 0.0)))
    stream(f, 10.0, OffboardSetpoint((0.0, 0.0, -4.0)))
    lost_s = f.t_s
    assert f.run(3.0, until=lambda f: not f.nav.offboard_fresh(f.t_s))
    assert f.t_s - lost_s == pytest.approx(1.0, abs=0.05)
    f.run(5.0)
    assert f.nav.mode is FlightMode.OFFBOARD and f.armed
    assert -f.position[2] == pytest.approx(4.0, abs=0.3)
    assert f.nav.landed_state is LandedState.IN_AIR