"""RETURN as PX4 flies it: RTL_TYPE's choice of destination and path, rally points,
RTL_DESCEND_ALT and RTL_LAND_DELAY, against the kinematic vehicle."""

import numpy as np
import pytest

from autopilot.navigator import FlightMode, LandedState, NavigatorConfig, StatusText
from autopilot.navigator import mission_items as mi
from autopilot.navigator.home import Home
from autopilot.navigator.rally import RALLY_POINT
from autopilot.navigator.rtl import HERE, HOME, MISSION_LANDING, RALLY, plan_return
from mavkit.geo import PX4_SITL_HOME, ned_to_geodetic

from .kinematic import KinematicFlight

ORIGIN = Home(PX4_SITL_HOME)


def item(command, north_m=None, east_m=None, alt_m=10.0, frame=mi.FRAME_GLOBAL_RELATIVE_ALT_INT, seq=0):
    """An item at (north, east) m from the SITL home, ``alt_m`` above home (None: no position)."""
    if north_m is None:
        return mi.MissionItem(seq, frame, command, 0, 0, 0, 0, 0, 0, alt_m)
    lat, lon, _ = ned_to_geodetic(north_m, east_m, 0.0, PX4_SITL_HOME)
    return mi.MissionItem(seq, frame, command, 0, 0, 0, 0, round(lat * 1e7), round(lon * 1e7), alt_m)


def rally(north_m, east_m, alt_m=0.0):
    return item(RALLY_POINT, north_m, east_m, alt_m)


def mission(*specs):
    return [item(cmd, *pos, seq=seq) for seq, (cmd, *pos) in enumerate(specs)]


def where(route):
    return route.kind, route.index, np.round(route.destination_ned_m[:2], 1).tolist()


# -- the destination -----------------------------------------------------------------------
def test_type_0_closest_of_home_and_rally_points():
    here = (100.0, 0.0, -10.0)
    assert where(plan_return(0, here, ORIGIN)) == (HOME, None, [0.0, 0.0])
    assert where(plan_return(0, here, ORIGIN, [rally(-50, 0), rally(80, 0)])) == (RALLY, 1, [80.0, 0.0])
    assert where(plan_return(0, here, ORIGIN, [rally(5, 0)])) == (HOME, None, [0.0, 0.0])   # <= 10 m from home
    assert where(plan_return(0, (50, 0, -10), ORIGIN, [rally(98.5, 0)]))[0] == HOME        # not 2 m closer
    assert where(plan_return(0, (50, 0, -10), ORIGIN, [rally(97.9, 0)]))[0] == RALLY
    assert where(plan_return(6, here, ORIGIN, [rally(80, 0)])) == (RALLY, 0, [80.0, 0.0])   # 6 as 0


def test_mission_landing_counts_for_types_1_and_3_only():
    plan = mission((mi.NAV_WAYPOINT, 50, 0), (mi.NAV_LAND, 200, 0))
    assert where(plan_return(0, (10, 0, -10), ORIGIN, mission=plan))[0] == HOME
    assert where(plan_return(1, (10, 0, -10), ORIGIN, mission=plan)) == (MISSION_LANDING, 1, [200.0, 0.0])
    assert where(plan_return(1, (10, 0, -10), ORIGIN)) == (HOME, None, [0.0, 0.0])        # neither
    assert where(plan_return(1, (10, 0, -10), ORIGIN, [rally(0, 150)], plan))[0] == RALLY
    assert where(plan_return(3, (10, 0, -10), ORIGIN, [rally(0, 150)], plan))[0] == HOME
    assert where(plan_return(3, (150, 0, -10), ORIGIN, [rally(0, 120)], plan))[0] == MISSION_LANDING
    assert where(plan_return(3, (0, 100, -10), ORIGIN, [rally(0, 120)], plan)) == (RALLY, 0, [0.0, 120.0])
    land_here = mission((mi.NAV_LAND,))                              # no position: not a landing
    assert where(plan_return(1, (10, 0, -10), ORIGIN, mission=land_here))[0] == HOME


def test_type_5_rally_points_only_else_land_here():
    assert plan_return(5, (40, 0, -10), ORIGIN).kind == HERE
    assert where(plan_return(5, (40, 0, -10), ORIGIN, [rally(3, 0)])) == (RALLY, 0, [3.0, 0.0])


MISSION_PATH = mission((mi.NAV_TAKEOFF,), (mi.NAV_WAYPOINT, 50, 0), (mi.NAV_WAYPOINT, 100, 0),
                       (mi.NAV_WAYPOINT, 100, 50), (mi.NAV_LAND, 0, 50))


def path(route):
    return [np.round(p, 1).tolist() for p in route.via_ned_m]


def test_type_2_flies_the_mission_on_to_its_landing_or_back_home():
    route = plan_return(2, (60, 0, -10), ORIGIN, mission=MISSION_PATH, current=2)
    assert route.kind == MISSION_LANDING and route.lands_directly
    assert path(route) == [[100.0, 0.0, -10.0], [100.0, 50.0, -10.0]]
    back = plan_return(2, (60, 0, -10), ORIGIN, mission=MISSION_PATH[:4], current=2)
    assert back.kind == HOME and path(back) == [[50.0, 0.0, -10.0]]      # takeoff: no position
    assert plan_return(2, (60, 0, -10), ORIGIN).kind == HOME              # no mission: home


def test_type_4_takes_the_mission_end_with_fewer_items_to_go():
    behind = plan_return(4, (20, 0, -10), ORIGIN, mission=MISSION_PATH, current=1)
    assert behind.kind == HOME and path(behind) == []                       # 4 - 1 >= 1: back
    ahead = plan_return(4, (100, 20, -10), ORIGIN, mission=MISSION_PATH, current=3)
    assert ahead.kind == MISSION_LANDING and path(ahead) == [[100.0, 50.0, -10.0]]


# -- flown ---------------------------------------------------------------------------------
def flying_at(north_m, east_m, alt_m, **config) -> KinematicFlight:
    f = KinematicFlight(NavigatorConfig(**config), v_max_m_s=5.0)
    f.arm()
    f.nav.takeoff(alt_m)
    f.run(20.0, until=lambda f: f.nav.mode is FlightMode.HOLD)
    f.nav.reposition(north_m, east_m, -alt_m)
    f.run(60.0, until=lambda f: np.linalg.norm(f.position - [north_m, east_m, -alt_m]) < 0.05)
    f.take_events()
    return f


def fly_return(f, seconds=120.0):
    """RETURN until disarmed: rows of (t, north, east, down, landing, the setpoint's down)."""
    assert f.nav.return_to_launch() is None
    track = []
    f.run(seconds, until=lambda f: track.append(
        (f.t_s, *f.position, f.nav.landed_state is LandedState.LANDING,
         f.out.setpoint.zeta_s_ned_m[2])) or not f.armed)
    return np.array(track)


def hover_before_landing(track, north_m, east_m, down_m):
    """(time from arriving at ``down_m`` above the point (the descent's target there, the
    vehicle within the acceptance radii) to the start of the landing; the largest altitude
    error in between)."""
    t, d = track[:, 0], track[:, 3]
    near = np.hypot(track[:, 1] - north_m, track[:, 2] - east_m) <= 2.0     # NAV_ACC_RAD
    there = (np.abs(d - down_m) <= 0.8) & (track[:, 5] == down_m)            # NAV_MC_ALT_RAD
    arrived = np.argmax(near & there)
    landing = np.argmax(track[:, 4] == 1.0)
    assert 0 < arrived <= landing
    return t[landing] - t[arrived], np.max(np.abs(d[arrived:landing + 1] - down_m))


def test_return_to_the_closest_rally_point_lands_there():
    f = flying_at(60.0, 0.0, 5.0, rtl_return_alt_m=10.0)
    assert f.nav.set_rally_points([rally(50, 20), rally(-40, 0)]) is None
    track = fly_return(f)
    assert not f.armed and f.nav.mode is FlightMode.RETURN
    np.testing.assert_allclose(f.position, [50.0, 20.0, 0.0], atol=0.02)
    assert min(track[:, 3]) == pytest.approx(-10.0, abs=0.1)              # RTL_RETURN_ALT above it
    assert "Return to rally point 0" in [e.text for e in f.of_type(StatusText)]


def test_rtl_descend_alt_then_rtl_land_delay_then_land():
    f = flying_at(40.0, 0.0, 5.0, rtl_return_alt_m=20.0, rtl_descend_alt_m=8.0, rtl_land_delay_s=3.0)
    track = fly_return(f)
    assert min(track[:, 3]) == pytest.approx(-20.0, abs=0.1)
    near_home = np.hypot(track[:, 1], track[:, 2]) <= 2.0
    assert track[np.argmax(near_home), 3] == pytest.approx(-20.0, abs=0.8)  # arrived at 20 m
    delay, error = hover_before_landing(track, 0.0, 0.0, -8.0)
    assert delay == pytest.approx(3.0, abs=0.05) and error < 0.8
    assert not f.armed
    np.testing.assert_allclose(f.position, 0.0, atol=0.02)


def test_without_land_delay_the_landing_starts_on_arrival():
    f = flying_at(40.0, 0.0, 5.0, rtl_return_alt_m=20.0, rtl_descend_alt_m=8.0)
    delay, _ = hover_before_landing(fly_return(f), 0.0, 0.0, -8.0)
    assert delay == pytest.approx(0.0, abs=0.05)


def test_descend_alt_is_above_the_rally_point_altitude():
    f = flying_at(60.0, 0.0, 5.0, rtl_return_alt_m=25.0, rtl_descend_alt_m=8.0, rtl_land_delay_s=2.0)
    f.nav.set_rally_points([rally(40, 0, alt_m=10.0)])
    track = fly_return(f)
    assert min(track[:, 3]) == pytest.approx(-35.0, abs=0.1)                # 25 m above the rally alt
    delay, error = hover_before_landing(track, 40.0, 0.0, -18.0)            # 8 m above its 10 m
    assert delay == pytest.approx(2.0, abs=0.05) and error < 0.8
    np.testing.assert_allclose(f.position, [40.0, 0.0, 0.0], atol=0.02)


def test_negative_land_delay_hovers_at_the_descend_altitude_and_never_lands():
    f = flying_at(30.0, 0.0, 15.0, rtl_return_alt_m=15.0, rtl_descend_alt_m=6.0, rtl_land_delay_s=-1.0)
    fly_return(f, seconds=90.0)
    assert f.armed and f.nav.mode is FlightMode.RETURN
    np.testing.assert_allclose(f.position, [0.0, 0.0, -6.0], atol=0.02)


def test_rally_points_are_validated():
    f = KinematicFlight()
    assert f.nav.set_rally_points([item(mi.NAV_WAYPOINT, 1, 1)]) == "item 0: command 16 is not a rally point"
    assert f.nav.rally_points == []
