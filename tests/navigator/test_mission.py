"""Missions against the kinematic vehicle: frames, item kinds, progress, pause and resume."""

import math

import numpy as np
import pytest

from autopilot.mavlink.translate import ned_to_geodetic
from autopilot.navigator import (FlightMode, MissionCurrentChanged, MissionFinished,
                                 MissionItemReached, MissionState, NavigatorConfig)
from autopilot.navigator import mission_items as mi
from autopilot.navigator.mission_runner import item_position_ned
from mavkit.geo import PX4_SITL_HOME

from .kinematic import KinematicFlight

HOME = PX4_SITL_HOME


def global_item(seq, command, north, east, alt_rel, frame=mi.FRAME_GLOBAL_RELATIVE_ALT_INT,
                p1=0.0, p2=0.0, p4=math.nan):
    lat, lon, _ = ned_to_geodetic(north, east, 0.0, HOME)
    return mi.MissionItem(seq, frame, command, p1, p2, 0.0, p4, round(lat * 1e7), round(lon * 1e7), alt_rel)


def do_item(seq, command, p1=0.0, p2=0.0):
    return mi.MissionItem(seq, mi.FRAME_MISSION, command, p1, p2, -1.0, 0.0, 0, 0, math.nan)


def reached(f):
    return [e.seq for e in f.of_type(MissionItemReached)]


@pytest.mark.parametrize("frame, z, down", [
    (mi.FRAME_GLOBAL_RELATIVE_ALT_INT, 10.0, -10.0), (mi.FRAME_GLOBAL_RELATIVE_ALT, 10.0, -10.0),
    (mi.FRAME_GLOBAL_INT, HOME[2] + 10.0, -10.0), (mi.FRAME_GLOBAL, HOME[2] + 10.0, -10.0)])
def test_global_frames_to_local_ned(frame, z, down):
    item = global_item(0, mi.NAV_WAYPOINT, 30.0, -40.0, z, frame=frame)
    np.testing.assert_allclose(item_position_ned(item, HOME, 0.0), [30.0, -40.0, down], atol=0.01)


def test_relative_altitude_is_above_home_and_local_frame_is_metres():
    item = global_item(0, mi.NAV_WAYPOINT, 0.0, 0.0, 10.0)
    assert item_position_ned(item, HOME, -3.0)[2] == pytest.approx(-13.0)
    local = mi.MissionItem(0, mi.FRAME_LOCAL_NED, mi.NAV_WAYPOINT, 0, 0, 0, 0, 4.0, 5.0, -6.0)
    assert item_position_ned(local, HOME, 0.0) == (4.0, 5.0, -6.0)
    land = mi.MissionItem(0, mi.FRAME_GLOBAL_RELATIVE_ALT_INT, mi.NAV_LAND, 0, 0, 0, 0, 0, 0, 0.0)
    assert all(math.isnan(v) for v in item_position_ned(land, HOME, 0.0)[:2])


def four_items():
    return [global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 5.0),
            global_item(1, mi.NAV_WAYPOINT, 20.0, 0.0, 5.0, p1=2.0),
            global_item(2, mi.NAV_LOITER_TIME, 20.0, 10.0, 5.0, p1=3.0),
            global_item(3, mi.NAV_LAND, 20.0, 10.0, 0.0)]


def test_mission_from_the_ground_completes_and_disarms():
    f = KinematicFlight()
    assert f.nav.start_mission() is not None                     # no mission
    assert f.nav.set_mission(four_items()) is None
    assert f.nav.mission_state is MissionState.NOT_STARTED
    f.arm()
    assert f.nav.start_mission() is None
    assert f.nav.mission_state is MissionState.ACTIVE
    assert f.run(120.0, until=lambda f: not f.armed)
    assert reached(f) == [0, 1, 2, 3]
    assert f.nav.mission_state is MissionState.COMPLETE
    assert len(f.of_type(MissionFinished)) == 1
    assert f.nav.mode is FlightMode.MISSION                    # ended with a landing
    np.testing.assert_allclose(f.position, [20.0, 10.0, 0.0], atol=0.05)
    seqs = [(e.seq, e.mission_state) for e in f.of_type(MissionCurrentChanged)]
    assert seqs[0] == (0, MissionState.NOT_STARTED) and seqs[-1] == (3, MissionState.COMPLETE)
    assert [s for s, _ in seqs] == sorted(s for s, _ in seqs)


def test_waypoint_hold_time_and_loiter_time_are_waited():
    f = KinematicFlight()
    f.nav.set_mission(four_items())
    f.arm()
    f.nav.start_mission()
    times = {}
    f.run(120.0, until=lambda f: [times.setdefault(s, f.t_s) for s in reached(f)] and not f.armed)
    assert times[2] - times[1] >= 3.0 + (10.0 - 2.0) / 3.0      # fly 10 m (NAV_ACC_RAD 2), loiter 3 s
    # the waypoint's 2 s: from the first sample inside its acceptance radius to reached(1)
    inside_s = times[0] + (20.0 - 2.0) / 3.0
    assert times[1] - inside_s >= 2.0


def test_implicit_takeoff_climbs_to_the_first_waypoint_altitude_then_flies():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 30.0, 0.0, 8.0),
                       global_item(1, mi.NAV_WAYPOINT, 30.0, 30.0, 1.0)])
    f.arm()
    f.nav.start_mission()
    f.run(3.0)
    assert abs(f.position[0]) < 0.01 and f.position[2] < -3.0   # vertical first
    assert f.run(60.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [0, 1]
    assert f.nav.mode is FlightMode.HOLD                       # PX4 loiters after the last item
    f.run(3.0)
    np.testing.assert_allclose(f.position, [30.0, 30.0, -1.0], atol=0.3)


def test_implicit_takeoff_goes_at_least_to_mis_takeoff_alt():
    f = KinematicFlight(NavigatorConfig(takeoff_alt_m=4.0))
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 0.0, 0.0, 1.0)])
    f.arm()
    f.nav.start_mission()
    top = []
    f.run(10.0, until=lambda f: top.append(f.position[2]) and False)
    assert min(top) < -4.0 + 0.8                                   # NAV_MC_ALT_RAD
    np.testing.assert_allclose(f.position, [0.0, 0.0, -1.0], atol=0.01)


def test_skipped_and_speed_items_are_reached_at_once_and_speed_applies():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 3.0),
                       do_item(1, mi.DO_CHANGE_SPEED, 1.0, 2.0),
                       do_item(2, 1000), do_item(3, 2000),
                       global_item(4, mi.NAV_WAYPOINT, 10.0, 0.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    f.run(15.0, until=lambda f: 1 in reached(f))
    assert reached(f) == [0, 1, 2, 3]
    assert f.out.speed_limit_m_s == 2.0


def test_rtl_item_switches_to_return_and_completes_the_mission():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 10.0, 0.0, 4.0),
                       do_item(1, mi.NAV_RETURN_TO_LAUNCH)])
    f.arm()
    f.nav.start_mission()
    assert f.run(60.0, until=lambda f: f.nav.mode is FlightMode.RETURN)
    assert reached(f) == [0, 1] and f.nav.mission_state is MissionState.COMPLETE
    assert f.run(80.0, until=lambda f: not f.armed)
    np.testing.assert_allclose(f.position, 0.0, atol=0.05)


def test_pause_and_resume_continue_from_the_current_item():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 0.0, 0.0, 3.0),
                       global_item(1, mi.NAV_WAYPOINT, 30.0, 0.0, 3.0),
                       global_item(2, mi.NAV_WAYPOINT, 30.0, 30.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    f.run(60.0, until=lambda f: f.position[0] > 10.0)
    assert f.nav.hold() is None                                 # MAVSDK pause_mission
    assert f.nav.mission_state is MissionState.PAUSED and f.nav.mission_current == 1
    f.run(3.0)
    paused_at = f.position.copy()
    f.run(3.0)
    np.testing.assert_allclose(f.position, paused_at, atol=0.05)
    assert f.nav.set_mode(FlightMode.MISSION) is None
    assert f.run(60.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [0, 1, 2]


def test_loiter_unlimited_holds_until_the_current_item_changes():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_LOITER_UNLIM, 5.0, 0.0, 3.0),
                       global_item(1, mi.NAV_WAYPOINT, 5.0, 5.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    f.run(20.0)
    assert reached(f) == [] and f.nav.mission_current == 0
    np.testing.assert_allclose(f.position, [5.0, 0.0, -3.0], atol=0.01)
    assert f.nav.set_current(1) is None
    assert f.run(20.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [1]
    assert f.nav.set_current(5) is not None


def test_delay_waits_in_place():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 3.0), do_item(1, mi.NAV_DELAY, 4.0),
                       global_item(2, mi.NAV_WAYPOINT, 5.0, 0.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    times = {}
    f.run(60.0, until=lambda f: [times.setdefault(s, f.t_s) for s in reached(f)] and 2 in times)
    assert times[1] - times[0] == pytest.approx(4.0, abs=0.05)


def test_mission_set_while_disarmed_starts_when_armed():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 0.0, 0.0, 3.0)])
    f.step()
    assert f.nav.set_mode(FlightMode.MISSION) is None           # QGC: mode first, then ARM
    assert f.nav.mission_state is MissionState.NOT_STARTED
    f.run(2.0)
    f.armed = True
    assert f.run(20.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)


def test_restarting_a_complete_mission_starts_over_and_a_bad_mission_is_refused():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_WAYPOINT, 0.0, 0.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    f.run(20.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    f.nav.start_mission()
    assert f.nav.mission_state is MissionState.ACTIVE and f.nav.mission_current == 0
    bad = [global_item(1, mi.NAV_WAYPOINT, 0.0, 0.0, 3.0)]          # seq must start at 0
    assert f.nav.set_mission(bad) is not None
    assert f.nav.set_mission([]) is None
    assert f.nav.mission_state is MissionState.NO_MISSION and f.nav.mode is FlightMode.HOLD


# --------------------------------------------------------------------------- DO_JUMP (PX4's semantics)

def jump_mission(repeat: int):
    """Take off, A (10 m north), B (10 m north, 10 m east), DO_JUMP to A repeat times, C (home)."""
    return [global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 4.0),
            global_item(1, mi.NAV_WAYPOINT, 10.0, 0.0, 4.0, p2=0.5),
            global_item(2, mi.NAV_WAYPOINT, 10.0, 10.0, 4.0, p2=0.5),
            do_item(3, mi.DO_JUMP, 1.0, float(repeat)),
            global_item(4, mi.NAV_WAYPOINT, 0.0, 0.0, 4.0, p2=0.5)]


@pytest.mark.parametrize("repeat", [0, 1, 3])
def test_do_jump_flies_the_leg_repeat_plus_one_times_and_never_makes_itself_current(repeat):
    f = KinematicFlight()
    assert f.nav.set_mission(jump_mission(repeat)) is None
    f.arm()
    f.nav.start_mission()
    assert f.run(300.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [0] + [1, 2] * (repeat + 1) + [4]          # the DO_JUMP is never reached
    currents = [e.seq for e in f.of_type(MissionCurrentChanged)]
    assert 3 not in currents                                        # MISSION_CURRENT shows the target
    assert currents.count(1) == repeat + 1
    assert f.nav.mission.jumps_done == {}                            # counts reset at the end
    f.run(5.0)
    np.testing.assert_allclose(f.position, [0.0, 0.0, -4.0], atol=0.6)


def test_do_jump_counts_start_again_when_the_mission_is_flown_again():
    f = KinematicFlight()
    f.nav.set_mission(jump_mission(1))
    f.arm()
    f.nav.start_mission()
    assert f.run(300.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    first = reached(f)
    f.events.clear()
    f.nav.start_mission()                                           # a complete mission restarts
    assert f.run(300.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == first


def test_set_current_onto_a_do_jump_follows_it_without_counting_a_repetition():
    f = KinematicFlight()
    f.nav.set_mission(jump_mission(2))
    f.arm()
    f.nav.start_mission()
    assert f.run(60.0, until=lambda f: 2 in reached(f))              # A, B, and the first jump
    assert f.nav.mission.jumps_done == {3: 1} and f.nav.mission_current == 1
    f.run(1.0)
    assert f.nav.set_current(3) is None                              # onto the DO_JUMP, flying
    assert f.nav.mission_current == 1                                # at once its target
    assert f.nav.mission.jumps_done == {3: 1}                        # not counted
    assert f.run(300.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    # A, B; A (restarted by the set-current), B; the second repetition; then C
    assert reached(f) == [0, 1, 2, 1, 2, 1, 2, 4]


def test_set_current_onto_a_do_jump_not_flying_keeps_it_until_the_mission_runs():
    f = KinematicFlight()
    f.nav.set_mission(jump_mission(0))
    assert f.nav.set_current(3) is None
    assert f.nav.mission_current == 3                                # as PX4 reports it
    f.arm()
    f.nav.start_mission()
    f.run(0.1)
    assert f.nav.mission_current == 4                                # repeat 0: past the jump


def test_a_do_jump_past_its_repeats_at_the_end_completes_the_mission():
    f = KinematicFlight()
    f.nav.set_mission(jump_mission(1)[:4])                           # ends with the DO_JUMP
    f.arm()
    f.nav.start_mission()
    assert f.run(300.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [0, 1, 2, 1, 2]
    assert f.nav.mode is FlightMode.HOLD


def test_do_jump_to_an_item_the_mission_does_not_have_is_refused():
    f = KinematicFlight()
    items = jump_mission(1)
    items[3] = do_item(3, mi.DO_JUMP, 9.0, 1.0)
    assert "DO_JUMP to item 9" in f.nav.set_mission(items)
    assert f.nav.mission.total == 0


def test_loiter_to_alt_flies_to_its_position_and_altitude_and_set_home_here_moves_home():
    f = KinematicFlight()
    f.nav.set_mission([global_item(0, mi.NAV_TAKEOFF, 0.0, 0.0, 3.0),
                       global_item(1, mi.NAV_LOITER_TO_ALT, 15.0, -5.0, 8.0),
                       do_item(2, mi.DO_SET_HOME, 1.0),
                       global_item(3, mi.NAV_WAYPOINT, 0.0, 0.0, 3.0)])
    f.arm()
    f.nav.start_mission()
    assert f.run(120.0, until=lambda f: f.nav.mission_state is MissionState.COMPLETE)
    assert reached(f) == [0, 1, 2, 3]
    np.testing.assert_allclose(f.nav.home.ned_m[:2], [15.0, -5.0], atol=2.0)    # where item 1 ended
