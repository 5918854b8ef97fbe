"""The geofence: geometry, fence validation, inclusion groups and exclusions, PX4's distance
limits, the load-time checks, and the breach reports."""

import math

import numpy as np
import pytest

from autopilot.geofence import (CIRCLE_EXCLUSION, CIRCLE_INCLUSION, FENCE_RETURN_POINT,
                                POLYGON_EXCLUSION, POLYGON_INCLUSION, Geofence, GeofenceConfig,
                                fence_areas, fence_error, outside_reason)
from autopilot.geofence.geometry import inside_circle, inside_polygon
from autopilot.navigator import mission_items as mi
from autopilot.navigator.events import SEVERITY_CRITICAL, SEVERITY_INFO
from mavkit.geo import PX4_SITL_HOME, ned_to_geodetic

HOME = np.zeros(3)


def at(north_m, east_m, command, param1=0.0, group=0.0, seq=0, frame=mi.FRAME_GLOBAL_INT):
    """A fence item at (north, east) m from the SITL home."""
    lat, lon, _ = ned_to_geodetic(north_m, east_m, 0.0, PX4_SITL_HOME)
    return mi.MissionItem(seq, frame, command, param1, group, 0.0, 0.0, round(lat * 1e7),
                          round(lon * 1e7), 0.0, False)


def polygon(corners, command=POLYGON_INCLUSION, group=0.0):
    return [at(n, e, command, len(corners), group) for n, e in corners]


def box(n0, e0, n1, e1, command=POLYGON_INCLUSION, group=0.0):
    return polygon([(n0, e0), (n0, e1), (n1, e1), (n1, e0)], command, group)


def circle(n, e, radius_m, command=CIRCLE_INCLUSION, group=0.0):
    return [at(n, e, command, radius_m, group)]


def areas(items):
    assert fence_error(items) is None
    return fence_areas(items, PX4_SITL_HOME)


# -- geometry ------------------------------------------------------------------------------
L_SHAPE = [(0, 0), (0, 30), (10, 30), (10, 10), (30, 10), (30, 0)]      # the notch: (20, 20)


@pytest.mark.parametrize("point, inside", [
    ((5, 5), True), ((5, 25), True), ((25, 5), True), ((20, 20), False), ((-1, 5), False),
    ((5, 31), False), ((9.9, 29.9), True), ((10.1, 10.1), False),
])
def test_point_in_a_concave_polygon_either_orientation(point, inside):
    assert inside_polygon(point, L_SHAPE) is inside
    assert inside_polygon(point, L_SHAPE[::-1]) is inside


def test_point_in_circle_is_strict():
    assert inside_circle((3.0, 4.0), (0.0, 0.0), 5.0001)
    assert not inside_circle((3.0, 4.0), (0.0, 0.0), 5.0)
    assert not inside_circle((30.0, 40.0), (0.0, 0.0), 49.0)


def test_fence_items_become_areas_in_local_metres():
    (square,) = areas(box(-50, -50, 50, 50))
    np.testing.assert_allclose(square.vertices_ne_m, [(-50, -50), (-50, 50), (50, 50), (50, -50)],
                               atol=0.02)                        # degE7 is 1 cm
    assert square.contains((40, -40)) and not square.contains((60, 0))
    (disc,) = areas(circle(100, 0, 20, CIRCLE_EXCLUSION))
    assert disc.center_ne_m == pytest.approx((100, 0), abs=0.02) and disc.radius_m == 20
    assert disc.contains((110, 10)) and not disc.contains((115, 15))
    assert [a.describe() for a in areas(box(0, 0, 1, 1) + circle(0, 0, 5, CIRCLE_EXCLUSION))] == [
        "inclusion polygon (items 0-3)", "exclusion circle (item 4)"]


# -- validation ----------------------------------------------------------------------------
def test_valid_fences_pass_and_the_return_point_is_kept_but_is_no_area():
    items = ([at(5, 5, FENCE_RETURN_POINT)] + box(-50, -50, 50, 50) + circle(0, 0, 80)
             + box(10, 10, 20, 20, POLYGON_EXCLUSION) + polygon([(0, 0), (5, 5), (0, 5)], group=1.0))
    assert fence_error(items) is None
    assert [a.command for a in fence_areas(items, PX4_SITL_HOME)] == [
        POLYGON_INCLUSION, CIRCLE_INCLUSION, POLYGON_EXCLUSION, POLYGON_INCLUSION]
    assert fence_error([]) is None


@pytest.mark.parametrize("items, result", [
    (polygon([(0, 0), (0, 5)]), mi.MISSION_ERROR),                            # 2 vertices
    ([at(0, 0, POLYGON_INCLUSION, math.nan)] * 3, mi.MISSION_INVALID_PARAM1),
    (box(0, 0, 5, 5)[:3], mi.MISSION_INVALID_PARAM1),                         # cut short
    (box(0, 0, 5, 5)[:3] + circle(0, 0, 9), mi.MISSION_INVALID_PARAM1),       # interrupted
    (box(0, 0, 5, 5)[:2] + box(0, 0, 5, 5, group=2.0)[2:], mi.MISSION_INVALID_PARAM1),
    (circle(0, 0, -1), mi.MISSION_INVALID_PARAM1),
    (circle(0, 0, math.inf), mi.MISSION_INVALID_PARAM1),
    (circle(0, 0, 5, group=0.5), mi.MISSION_INVALID_PARAM2),
    ([at(0, 0, 16)], mi.MISSION_UNSUPPORTED),
    ([at(0, 0, CIRCLE_INCLUSION, 5.0, frame=mi.FRAME_LOCAL_NED)], mi.MISSION_UNSUPPORTED_FRAME),
    ([mi.MissionItem(0, 5, CIRCLE_INCLUSION, 5.0, 0, 0, 0, math.nan, 0, 0)], mi.MISSION_INVALID_PARAM5_X),
    ([mi.MissionItem(0, 5, CIRCLE_INCLUSION, 5.0, 0, 0, 0, 0, 2_000_000_000, 0)],
     mi.MISSION_INVALID_PARAM5_X),
])
def test_invalid_fences_are_refused_with_their_result(items, result):
    refusal = fence_error(items)
    assert refusal is not None and refusal.result == result, refusal


def test_an_open_polygon_is_fine_while_the_upload_is_in_progress():
    assert fence_error(box(0, 0, 5, 5)[:3], complete=False) is None
    assert fence_error(box(0, 0, 5, 5)[:3], complete=True).result == mi.MISSION_INVALID_PARAM1


# -- inclusion groups and exclusions -------------------------------------------------------
def test_no_areas_allow_everything():
    assert outside_reason((), (1e6, 1e6)) is None


def test_inclusion_areas_of_one_group_all_apply_as_in_px4():
    fence = areas(box(-50, -50, 50, 50) + circle(50, 0, 40))           # overlap: 10 < n < 50
    assert outside_reason(fence, (20, 0)) is None
    assert outside_reason(fence, (0, 0)) == "outside the inclusion circle (item 4)"
    assert outside_reason(fence, (70, 0)) == "outside the inclusion polygon (items 0-3)"


def test_inclusion_groups_allow_any_one_group():
    fence = areas(box(-50, -50, 50, 50, group=0.0) + box(100, -10, 200, 10, group=1.0))
    assert outside_reason(fence, (0, 0)) is None and outside_reason(fence, (150, 0)) is None
    assert outside_reason(fence, (75, 0)) == "outside every inclusion group (2 groups)"


def test_exclusions_cut_holes_and_apply_without_inclusions():
    fence = areas(box(-50, -50, 50, 50) + circle(20, 20, 10, CIRCLE_EXCLUSION))
    assert outside_reason(fence, (20, 25)) == "inside the exclusion circle (item 4)"
    assert outside_reason(fence, (-20, -20)) is None
    only = areas(box(10, 10, 20, 20, POLYGON_EXCLUSION))
    assert outside_reason(only, (15, 15)) == "inside the exclusion polygon (items 0-3)"
    assert outside_reason(only, (500, 0)) is None


# -- the vehicle's geofence ----------------------------------------------------------------
def test_max_distances_from_home():
    gf = Geofence(GeofenceConfig(max_hor_dist_m=100.0, max_ver_dist_m=40.0))
    assert gf.breach([60, 79, -39.9], HOME) is None
    assert gf.breach([60, 80, -10], HOME) == "100.0 m from home, GF_MAX_HOR_DIST is 100 m"
    assert gf.breach([0, 0, -40], HOME) == "40.0 m above home, GF_MAX_VER_DIST is 40 m"
    assert gf.breach([0, 0, 50], HOME) is None                      # below home: no limit
    moved_home = np.array([200.0, 0.0, -20.0])
    assert gf.breach([250, 0, -50], moved_home) is None
    assert Geofence(GeofenceConfig()).breach([1e4, 0, -1e3], HOME) is None     # 0: no limits


def test_gf_action_none_checks_nothing():
    gf = Geofence(GeofenceConfig(gf_action=0, max_hor_dist_m=10.0))
    assert gf.set_items(box(-50, -50, 50, 50), HOME) is None
    assert gf.breach([500, 0, -5], HOME) is None
    gf.configure(GeofenceConfig(gf_action=1, max_hor_dist_m=10.0))
    assert gf.breach([500, 0, -5], HOME).endswith("GF_MAX_HOR_DIST is 10 m")


def test_breach_order_distance_first_then_areas():
    gf = Geofence(GeofenceConfig(max_hor_dist_m=100.0))
    assert gf.set_items(box(-50, -50, 50, 50), HOME) is None
    assert gf.breach([60, 0, -5], HOME) == "outside the inclusion polygon (items 0-3)"
    assert gf.breach([120, 0, -5], HOME).startswith("120.0 m from home")


def test_upload_must_contain_home_and_the_flying_vehicle():
    gf = Geofence()
    assert gf.set_items(box(10, 10, 50, 50), HOME) == "doesn't contain Home position"
    assert gf.set_items(circle(0, 0, 30, CIRCLE_EXCLUSION), HOME) == "doesn't contain Home position"
    assert gf.items == [] and gf.areas == ()
    assert gf.set_items(box(-50, -50, 50, 50), HOME, position_ned_m=[70, 0, -10]) == (
        "doesn't contain current vehicle position")
    assert gf.set_items(box(-50, -50, 50, 50), HOME, position_ned_m=[40, 0, -10]) is None
    assert len(gf.items) == 4 and len(gf.areas) == 1
    gf.configure(GeofenceConfig(gf_action=0))                     # PX4: only checked with an action
    assert gf.set_items(box(-10, -10, 10, 10), HOME, position_ned_m=[70, 0, -10]) is None
    assert gf.set_items([], HOME) is None and gf.areas == ()
    assert gf.set_items(box(0, 0, 5, 5)[:3], HOME).startswith("the polygon of item 0 has 4")


def test_check_reports_when_a_breach_starts_and_ends_once():
    gf = Geofence()
    gf.set_items(box(-50, -50, 50, 50), HOME)
    assert gf.check([0, 0, -5], HOME) == (None, None)
    reason, news = gf.check([60, 0, -5], HOME)
    assert reason == "outside the inclusion polygon (items 0-3)"
    assert (news.severity, news.text) == (SEVERITY_CRITICAL, f"Geofence breached: {reason}")
    assert gf.check([70, 0, -5], HOME) == (reason, None)
    reason, news = gf.check([10, 0, -5], HOME)
    assert reason is None and (news.severity, news.text) == (SEVERITY_INFO, "Geofence: inside again")
    assert gf.check([10, 0, -5], HOME) == (None, None)
