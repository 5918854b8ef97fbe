"""Geofences, rally points and Return with the real clients.

* MAVSDK's Geofence plugin (4.x ``mavsdk.asyncio`` and mavsdk-grpc) uploads a polygon and a
  circle; they download again as uploaded; a goto past the polygon is a breach (the vehicle's
  STATUSTEXT "Geofence breached: ..." when it crosses, "Geofence: inside again" when back);
  with the commander's failsafes, GF_ACTION then acts on it.
* MAVSDK's MissionRaw uploads rally points (mission_type rally); Return goes to the closest
  one, descends to RTL_DESCEND_ALT above it, waits RTL_LAND_DELAY and lands there (the
  simulator's true trajectory).
* pymavlink uploads and downloads fence and rally lists as QGroundControl does, and gets
  PX4's MISSION_ACK errors for invalid fences.
"""

from __future__ import annotations

import asyncio
import contextlib
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest

from .common import ESTIMATE_H_M, SHARED_SPEED, M, listen, wait_until
from .mavsdk_support import HOME, eventually, first, grpc_drone, native_system, offset_latlon, run
from .test_mavsdk import native_wait_disarmed, native_wait_healthy, start, truth

FENCE_HALF_M = 30.0           # the inclusion square: +-30 m around home
EXCLUSION_NE_M, EXCLUSION_R_M = (-15.0, 15.0), 5.0
FLOW_TIMEOUT_S = 150.0


def fence_corners():
    return [offset_latlon(n, e) for n, e in ((-FENCE_HALF_M, -FENCE_HALF_M), (FENCE_HALF_M, -FENCE_HALF_M),
                                            (FENCE_HALF_M, FENCE_HALF_M), (-FENCE_HALF_M, FENCE_HALF_M))]


def assert_same_fence(downloaded, corners, circle_ll):
    """The downloaded GeofenceData is the uploaded polygon and circle (degE7 on the wire)."""
    (polygon,) = downloaded.polygons
    assert polygon.fence_type.name == "INCLUSION"
    got = [(p.latitude_deg, p.longitude_deg) for p in polygon.points]
    np.testing.assert_allclose(got, corners, atol=1.5e-7)
    (circle,) = downloaded.circles
    assert circle.fence_type.name == "EXCLUSION" and circle.radius == pytest.approx(EXCLUSION_R_M)
    np.testing.assert_allclose((circle.point.latitude_deg, circle.point.longitude_deg), circle_ll,
                               atol=1.5e-7)


@contextlib.asynccontextmanager
async def native_vehicle(ep):
    """The 4.x plugins these flows use, on the connected vehicle once it is healthy."""
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.geofence import GeofenceAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    async with native_system(ep.api_url) as system:
        v = SimpleNamespace(action=ActionAsync(system), telemetry=TelemetryAsync(system),
                            param=ParamAsync(system), geofence=GeofenceAsync(system),
                            mission_raw=MissionRawAsync(system))
        await native_wait_healthy(v.telemetry)
        yield v


async def take_off(v) -> None:
    await v.action.arm()
    await v.action.takeoff()
    await eventually(v.telemetry.in_air, 20.0, "in the air")


def north_m(position) -> float:
    return math.radians(position.latitude_deg - HOME[0]) * 6378137.0


# =========================================================================== Geofence plugin

def test_geofence_plugin_grpc_uploads_downloads_and_clears(shared_sitl):
    from mavsdk_grpc.geofence import Circle, FenceType, GeofenceData, Point, Polygon

    sitl, ep = start(shared_sitl)
    corners, circle_ll = fence_corners(), offset_latlon(*EXCLUSION_NE_M)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            async for state in drone.core.connection_state():
                if state.is_connected:
                    break
            polygon = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
            circle = Circle(Point(*circle_ll), EXCLUSION_R_M, FenceType.EXCLUSION)
            print("Uploading geofence...")
            await drone.geofence.upload_geofence(GeofenceData([polygon], [circle]))
            assert_same_fence(await drone.geofence.download_geofence(), corners, circle_ll)
            await drone.geofence.clear_geofence()
            cleared = await drone.geofence.download_geofence()
            assert cleared.polygons == [] and cleared.circles == []

    run(flow(), FLOW_TIMEOUT_S)


def test_geofence_plugin_native_fence_is_breached_by_a_goto_past_it(shared_sitl):
    """The vehicle's breach STATUSTEXT arrives when its reported position crosses the fence
    line, not before, and once (GF_ACTION 1: warn, keep flying)."""
    from mavsdk.asyncio.plugins.geofence import Circle, FenceType, GeofenceData, Point, Polygon

    sitl, ep = start(shared_sitl, speed="4")
    corners, circle_ll = fence_corners(), offset_latlon(*EXCLUSION_NE_M)
    texts: list[tuple[float, str]] = []
    norths: list[tuple[float, float]] = []

    async def flow():
        async with native_vehicle(ep) as v:
            async def watch():
                async for status in v.telemetry.subscribe_status_text():
                    texts.append((time.monotonic(), status.text))

            async def track():
                async for p in v.telemetry.subscribe_position():
                    norths.append((time.monotonic(), north_m(p)))
            tasks = [asyncio.ensure_future(watch()), asyncio.ensure_future(track())]

            polygon = Polygon([Point(lat, lon) for lat, lon in corners], FenceType.INCLUSION)
            circle = Circle(Point(*circle_ll), EXCLUSION_R_M, FenceType.EXCLUSION)
            print("Uploading geofence...")
            await v.geofence.upload_geofence(GeofenceData([polygon], [circle]))
            assert_same_fence(await v.geofence.download_geofence(), corners, circle_ll)
            await v.param.set_param_int("GF_ACTION", 1)                # warning only
            await v.param.set_param_float("MPC_XY_CRUISE", 1.0)        # a slow, precise crossing
            await take_off(v)
            await asyncio.sleep(2.0)
            assert not [t for _, t in texts if t.startswith("Geofence")], texts

            target_lat, target_lon = offset_latlon(FENCE_HALF_M + 8.0, 0.0)
            await v.action.goto_location(target_lat, target_lon, HOME[2] + 5.0, 0.0)

            def breached():
                return [w for w, t in texts if t == "Geofence breached: outside the inclusion "
                        "polygon (items 0-3)"]

            async def crossed():
                return breached()
            await eventually(crossed, 60.0, "the breach STATUSTEXT")
            at = breached()[0]
            north_then = min(norths, key=lambda s: abs(s[0] - at))[1]
            assert FENCE_HALF_M - 0.5 < north_then < FENCE_HALF_M + 1.5, north_then

            await v.action.goto_location(*offset_latlon(0.0, 0.0), HOME[2] + 5.0, 0.0)

            async def back_inside():
                return "Geofence: inside again" in [t for _, t in texts]
            await eventually(back_inside, 60.0, "the back-inside STATUSTEXT")
            assert len(breached()) == 1
            for task in tasks:
                task.cancel()

    run(flow(), FLOW_TIMEOUT_S)
    rows = truth(sitl)
    assert max(r["north"] for r in rows) > FENCE_HALF_M                # it did fly past


def test_goto_past_the_fence_triggers_gf_action_return(shared_sitl):
    """GF_ACTION 3: the breach ends in Return (after COM_FAIL_ACT_T), home, landed, disarmed."""
    from mavsdk.asyncio.plugins.geofence import FenceType, GeofenceData, Point, Polygon
    from mavsdk.asyncio.plugins.telemetry import FlightMode

    sitl, ep = start(shared_sitl)

    async def flow():
        async with native_vehicle(ep) as v:
            polygon = Polygon([Point(lat, lon) for lat, lon in fence_corners()], FenceType.INCLUSION)
            await v.geofence.upload_geofence(GeofenceData([polygon], []))
            await v.param.set_param_int("GF_ACTION", 3)
            await take_off(v)
            await v.action.goto_location(*offset_latlon(3 * FENCE_HALF_M, 0.0), HOME[2] + 5.0, 0.0)

            async def returning():
                return await v.telemetry.flight_mode() == FlightMode.RETURN_TO_LAUNCH
            await eventually(returning, 40.0, "Return after the breach")
            await native_wait_disarmed(v.telemetry, 90.0)

    run(flow(), FLOW_TIMEOUT_S)
    rows = truth(sitl)
    assert max(r["north"] for r in rows) < FENCE_HALF_M + 15.0, "flew on past the fence"
    last = rows[-1]
    assert last["landed"] == 1.0 and math.hypot(last["north"], last["east"]) < 1.0, last


# =========================================================================== rally points, Return

RALLY_NE_M = [(40.0, 30.0), (-60.0, 0.0)]
AWAY_NE_M = (50.0, 0.0)          # home 50 m, rally 0 31.6 m, rally 1 110 m away
RETURN_ALT_M, DESCEND_ALT_M, LAND_DELAY_S = 15.0, 6.0, 4.0


def rally_items(cls):
    """NAV_RALLY_POINT items on the ground at each point (GLOBAL_RELATIVE_ALT_INT, alt 0), as
    MissionRaw items of either generation (same field order)."""
    items = []
    for seq, (n, e) in enumerate(RALLY_NE_M):
        lat, lon = offset_latlon(n, e)
        items.append(cls(seq, 6, 5100, 0, 1, 0.0, 0.0, 0.0, 0.0, round(lat * 1e7), round(lon * 1e7),
                         0.0, 2))
    return items


def raw_fields(item):
    return (item.seq, item.frame, item.command, item.param1, item.param2, item.param3, item.param4,
            item.x, item.y, item.z, item.mission_type)


def test_mission_raw_grpc_rally_points_round_trip(shared_sitl):
    from mavsdk_grpc.mission_raw import MissionItem

    sitl, ep = start(shared_sitl)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            async for state in drone.core.connection_state():
                if state.is_connected:
                    break
            items = rally_items(MissionItem)
            await drone.mission_raw.upload_rally_points(items)
            downloaded = await drone.mission_raw.download_rallypoints()
            assert [raw_fields(d) for d in downloaded] == [raw_fields(u) for u in items]

    run(flow(), FLOW_TIMEOUT_S)


def test_return_to_the_closest_rally_point_with_descend_alt_and_land_delay(shared_sitl):
    from mavsdk.asyncio.plugins.mission_raw import MissionItem
    from mavsdk.asyncio.plugins.telemetry import FlightMode

    # ground truth: the hover's duration is measured inside a 0.8 m band of the true height,
    # narrower than the estimate's vertical error (ESTIMATE_V_M)
    sitl, ep = start(shared_sitl, state_source="ground-truth")

    async def flow():
        async with native_vehicle(ep) as v:
            items = rally_items(MissionItem)
            await v.mission_raw.upload_rally_points(items)
            assert [raw_fields(d) for d in await v.mission_raw.download_rallypoints()] == [
                raw_fields(u) for u in items]
            await v.param.set_param_int("RTL_TYPE", 3)
            await v.param.set_param_float("RTL_RETURN_ALT", RETURN_ALT_M)
            await v.param.set_param_float("RTL_DESCEND_ALT", DESCEND_ALT_M)
            await v.param.set_param_float("RTL_LAND_DELAY", LAND_DELAY_S)
            await take_off(v)
            await v.action.goto_location(*offset_latlon(*AWAY_NE_M), HOME[2] + 10.0, 0.0)

            async def arrived():
                p = await v.telemetry.position()
                return abs(north_m(p) - AWAY_NE_M[0]) < 1.0 and abs(p.relative_altitude_m - 10.0) < 0.5
            await eventually(arrived, 40.0, "arrival away from home")
            await v.action.return_to_launch()
            assert await first(v.telemetry.subscribe_flight_mode()) == FlightMode.RETURN_TO_LAUNCH
            await native_wait_disarmed(v.telemetry, 120.0)

    run(flow(), FLOW_TIMEOUT_S)
    rows = truth(sitl)
    t = np.array([r["t"] for r in rows])
    n, e, up = (np.array([r[k] for r in rows]) for k in ("north", "east", "down"))
    up = -up
    rn, re_ = RALLY_NE_M[0]
    last = rows[-1]
    assert last["landed"] == 1.0 and math.hypot(last["north"] - rn, last["east"] - re_) < 0.5 + ESTIMATE_H_M, last
    returning = t > t[np.argmax((np.abs(n - AWAY_NE_M[0]) < 1.0) & (np.abs(up - 10.0) < 0.5))]
    top = max(up[returning])                       # RTL_RETURN_ALT above the rally point (on the
    assert RETURN_ALT_M - 0.5 < top < RETURN_ALT_M + 2.0, top     # ground), the climb overshoots
    # the hover at RTL_DESCEND_ALT above the rally point: the longest stretch within
    # NAV_MC_ALT_RAD of it, from the end of the descent ramp (MPC_Z_VEL_MAX_DN) to the first metre of the
    # landing (~0.8 m/s there): RTL_LAND_DELAY plus about 3 s (7.1 s measured for 4 s)
    over = returning & (np.hypot(n - rn, e - re_) < 2.0) & (np.abs(up - DESCEND_ALT_M) < 0.8)
    edges = np.flatnonzero(np.diff(np.r_[0, over.astype(int), 0]))
    begin, end = max(zip(edges[::2], edges[1::2]), key=lambda r: r[1] - r[0])
    assert t[end - 1] - t[begin] == pytest.approx(LAND_DELAY_S + 3.0, abs=1.5)
    assert np.median(up[begin:end]) == pytest.approx(DESCEND_ALT_M, abs=0.3)
    assert np.all(up[end:] < DESCEND_ALT_M - 0.7)                   # then it only goes down


# =========================================================================== as QGroundControl

def upload(conn, items, mission_type):
    """QGroundControl's PlanManager: MISSION_COUNT, then a MISSION_ITEM_INT per request."""
    conn.mav.mission_count_send(1, 1, len(items), mission_type)
    while True:
        m = wait_until(conn, ["MISSION_REQUEST_INT", "MISSION_ACK"], lambda m: m.get_srcComponent() == 1,
                       5, "request or ack")
        if m.get_type() == "MISSION_ACK":
            return m
        assert m.mission_type == mission_type
        frame, command, p1, p2, lat, lon, alt = items[m.seq]
        conn.mav.mission_item_int_send(1, 1, m.seq, frame, command, 0, 1, p1, p2, 0, 0,
                                       round(lat * 1e7), round(lon * 1e7), alt, mission_type)


def download(conn, mission_type):
    conn.mav.mission_request_list_send(1, 1, mission_type)
    n = wait_until(conn, "MISSION_COUNT", lambda m: m.mission_type == mission_type, 5, "count").count
    items = []
    for seq in range(n):
        conn.mav.mission_request_int_send(1, 1, seq, mission_type)
        m = wait_until(conn, "MISSION_ITEM_INT", lambda m: m.seq == seq, 5, f"item {seq}")
        assert m.mission_type == mission_type
        items.append((m.frame, m.command, m.param1, m.param2, m.x / 1e7, m.y / 1e7, m.z))
    conn.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, mission_type)
    return items


def statustext_containing(conn, phrase: str, timeout_s: float = 5.0) -> str:
    """The next STATUSTEXT containing ``phrase``, its chunks (MAVLink 2 id, chunk_seq) joined."""
    chunks: dict[int, list[str]] = {}
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.5)
        if m is None:
            continue
        chunks.setdefault(m.id, []).append(m.text)
        if phrase in "".join(chunks[m.id]):
            return "".join(chunks[m.id])
    raise AssertionError(f"no STATUSTEXT with {phrase!r} within {timeout_s} s: {chunks}")


def as_sent(items):
    return [(f, c, p1, p2, round(lat * 1e7) / 1e7, round(lon * 1e7) / 1e7, z)
            for f, c, p1, p2, lat, lon, z in items]


def test_qgc_uploads_and_downloads_fence_and_rally_and_gets_px4s_errors(shared_sitl):
    ep = shared_sitl(speed=SHARED_SPEED).endpoints
    conn = listen(ep.gcs_remote[1], source_component=M.MAV_COMP_ID_MISSIONPLANNER)
    poly = M.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION
    fence = ([(M.MAV_FRAME_GLOBAL, poly, 4, 0, lat, lon, 0.0) for lat, lon in fence_corners()]
             + [(M.MAV_FRAME_GLOBAL, M.MAV_CMD_NAV_FENCE_CIRCLE_EXCLUSION, EXCLUSION_R_M, 0,
                 *offset_latlon(*EXCLUSION_NE_M), 0.0),
                (M.MAV_FRAME_GLOBAL, M.MAV_CMD_NAV_FENCE_RETURN_POINT, 0, 0, *offset_latlon(5, 5),
                 HOME[2] + 10.0)])
    rally = [(M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_CMD_NAV_RALLY_POINT, 0, 0, *offset_latlon(n, e), 20.0)
             for n, e in RALLY_NE_M]
    for items, kind in ((fence, M.MAV_MISSION_TYPE_FENCE), (rally, M.MAV_MISSION_TYPE_RALLY)):
        ack = upload(conn, items, kind)
        assert (ack.type, ack.mission_type, ack.target_component) == (M.MAV_MISSION_ACCEPTED, kind, 190)
        assert download(conn, kind) == as_sent(items)
    assert download(conn, M.MAV_MISSION_TYPE_MISSION) == []

    # invalid fences: PX4's result, a STATUSTEXT saying why, the stored fence unchanged
    two = [(M.MAV_FRAME_GLOBAL, poly, 2, 0, lat, lon, 0.0) for lat, lon in fence_corners()[:2]]
    ack = upload(conn, two, M.MAV_MISSION_TYPE_FENCE)
    assert ack.type == M.MAV_MISSION_ERROR
    assert statustext_containing(conn, "at least 3 vertices") == (
        "Geofence refused: item 0: a polygon needs at least 3 vertices (vertex count 2.0)")
    away = [(M.MAV_FRAME_GLOBAL, poly, 4, 0, lat + 0.01, lon, 0.0) for lat, lon in fence_corners()]
    ack = upload(conn, away, M.MAV_MISSION_TYPE_FENCE)
    assert ack.type == M.MAV_MISSION_DENIED
    assert statustext_containing(conn, "Home") == "Geofence refused: doesn't contain Home position"
    assert download(conn, M.MAV_MISSION_TYPE_FENCE) == as_sent(fence)

    conn.mav.mission_clear_all_send(1, 1, M.MAV_MISSION_TYPE_FENCE)
    ack = wait_until(conn, "MISSION_ACK", lambda m: m.mission_type == M.MAV_MISSION_TYPE_FENCE, 5, "ack")
    assert ack.type == M.MAV_MISSION_ACCEPTED
    assert download(conn, M.MAV_MISSION_TYPE_FENCE) == []
    assert download(conn, M.MAV_MISSION_TYPE_RALLY) == as_sent(rally)
