"""The official MAVSDK-Python examples' flows against the SITL, with both client generations.

Each test gets the session's shared SITL reset at rest at the origin (``shared_sitl``), runs the example's calls in the
example's order (connect, health loop, arm, ...) and checks where the vehicle went, with the
client's own telemetry and the simulator's true trajectory (``record`` CSV).

* ``*_grpc``: the gRPC API, ``import mavsdk_grpc as mavsdk`` (mavsdk-grpc 4.0.5), as the
  examples in MAVSDK-Python ``examples/``;
* ``*_native``: the 4.x API, ``from mavsdk.asyncio import Mavsdk, ...`` (mavsdk 4.1.0), as the
  examples in MAVSDK ``py/mavsdk/examples/asyncio``.

Telemetry rates are in simulation time; MAVSDK's offboard setpoints (20 Hz) and its sleeps are
wall-clock, so the SITL runs at a moderate speed-up (``SPEED``).
"""

from __future__ import annotations

import asyncio
import math

import pytest

from .common import ESTIMATE_H_M, ESTIMATE_SPREAD_H_M, ESTIMATE_V_M, SHARED_SPEED
from .mavsdk_support import (HOME, eventually, first, grpc_drone, native_system, ned_offset_m,
                             offset_latlon, run)

SPEED = SHARED_SPEED
TAKEOFF_ALT_M = 2.5          # MIS_TAKEOFF_ALT default
FLOW_TIMEOUT_S = 90.0


def start(shared_sitl, speed: str = SPEED, **options):
    """The shared vehicle with these options, reset: (handle, endpoints)."""
    handle = shared_sitl(speed=speed, **options)
    return handle, handle.endpoints


def truth(handle):
    """The true trajectory since the reset, up to now."""
    return handle.truth()


# --------------------------------------------------------------------------- gRPC helpers

async def grpc_wait_connected_and_healthy(drone):
    print("Waiting for drone to connect...")
    async for state in drone.core.connection_state():
        if state.is_connected:
            print("-- Connected to drone!")
            break
    print("Waiting for drone to have a global position estimate...")
    async for health in drone.telemetry.health():
        if health.is_global_position_ok and health.is_home_position_ok:
            print("-- Global position estimate OK")
            break


async def grpc_wait_disarmed(drone, timeout_s: float = 30.0):
    async def disarmed():
        async for armed in drone.telemetry.armed():
            if not armed:
                return True
    await asyncio.wait_for(disarmed(), timeout_s)


# --------------------------------------------------------------------------- native helpers

async def native_wait_healthy(telemetry):
    print("Waiting for drone to have a global position estimate...")
    async for health in telemetry.subscribe_health():
        if (health.is_gyrometer_calibration_ok and health.is_accelerometer_calibration_ok
                and health.is_magnetometer_calibration_ok and health.is_local_position_ok
                and health.is_global_position_ok and health.is_home_position_ok):
            print("-- Global position state is good enough for flying.")
            break


async def native_wait_disarmed(telemetry, timeout_s: float = 30.0):
    async def disarmed():
        async for armed in telemetry.subscribe_armed():
            if not armed:
                return True
    await asyncio.wait_for(disarmed(), timeout_s)


def assert_took_off_and_landed(rows, min_alt_m: float, horizontal_m: float = 0.5 + ESTIMATE_SPREAD_H_M):
    """Climbed above ``min_alt_m`` and landed where it took off: the estimate held the take-off
    point, so the truth lands off it by the receiver's change of error meanwhile."""
    top = max(-r["down"] for r in rows)
    assert top > min_alt_m, f"climbed only to {top:.2f} m"
    last = rows[-1]
    assert last["landed"] == 1.0 and -last["down"] < 0.1, f"not on the ground at the end: {last}"
    assert math.hypot(last["north"], last["east"]) < horizontal_m, f"landed away from home: {last}"


# =========================================================================== takeoff_and_land

def test_takeoff_and_land_grpc(shared_sitl):
    sitl, ep = start(shared_sitl)
    texts = []

    async def print_status_text(drone):
        try:
            async for status_text in drone.telemetry.status_text():
                texts.append(status_text.text)
        except asyncio.CancelledError:
            return

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            status_text_task = asyncio.ensure_future(print_status_text(drone))
            await grpc_wait_connected_and_healthy(drone)
            print("-- Arming")
            await drone.action.arm()
            print("-- Taking off")
            await drone.action.takeoff()
            await asyncio.sleep(1.5)
            assert await first(drone.telemetry.in_air())
            alt = (await first(drone.telemetry.position())).relative_altitude_m
            assert abs(alt - TAKEOFF_ALT_M) < 0.3, alt
            print("-- Landing")
            await drone.action.land()
            await grpc_wait_disarmed(drone)            # auto-disarm after touchdown
            assert not await first(drone.telemetry.in_air())
            status_text_task.cancel()
            assert texts, "no STATUSTEXT during the flight"

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl), TAKEOFF_ALT_M - 0.2)


def test_takeoff_and_land_native(shared_sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    sitl, ep = start(shared_sitl)

    async def flow():
        async with native_system(ep.api_url) as system:
            action = ActionAsync(system)
            telemetry = TelemetryAsync(system)
            takeoff_alt = await action.get_takeoff_altitude()
            rtl_alt = await action.get_return_to_launch_altitude()
            print(f"Takeoff altitude: {takeoff_alt} m, RTL altitude: {rtl_alt} m")
            assert abs(takeoff_alt - TAKEOFF_ALT_M) < 1e-4
            assert abs(rtl_alt - 30.0) < 1e-4
            print("-- Arming")
            await action.arm()
            print("-- Taking off")
            await action.takeoff()

            async def at_takeoff_altitude():
                alt = (await telemetry.position()).relative_altitude_m
                return alt if abs(alt - TAKEOFF_ALT_M) < 0.3 else None
            await eventually(at_takeoff_altitude, 10.0, "at the takeoff altitude")
            assert await telemetry.in_air()
            print("-- Landing")
            await action.land()
            await native_wait_disarmed(telemetry)
            assert not await telemetry.in_air()

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl), TAKEOFF_ALT_M - 0.2)


# =========================================================================== goto

GOTO_NE_M = (6.0, -4.0)       # the example flies ~190 m west; a short hop keeps the test fast
GOTO_CLIMB_M = 4.0            # the example: home AMSL + 20 m


def assert_holding_at(rows, north, east, alt, tol_m=1.0):
    last = rows[-1]
    err = math.dist((last["north"], last["east"], -last["down"]), (north, east, alt))
    assert err < tol_m, f"true position {last} is {err:.2f} m from the goto target"


def test_goto_grpc(shared_sitl):
    sitl, ep = start(shared_sitl)
    target_lat, target_lon = offset_latlon(*GOTO_NE_M)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_wait_connected_and_healthy(drone)
            print("Fetching amsl altitude at home location....")
            async for terrain_info in drone.telemetry.home():
                absolute_altitude = terrain_info.absolute_altitude_m
                break
            assert abs(absolute_altitude - HOME[2]) < 0.1, absolute_altitude
            print("-- Arming")
            await drone.action.arm()
            print("-- Taking off")
            await drone.action.takeoff()
            await asyncio.sleep(0.15)                  # the example's 1 s: still in TAKEOFF
            flying_alt = absolute_altitude + GOTO_CLIMB_M
            await drone.action.goto_location(target_lat, target_lon, flying_alt, 0)

            async def arrived():
                p = await first(drone.telemetry.position())
                n, e = ned_offset_m(target_lat, target_lon, p.latitude_deg, p.longitude_deg)
                err = math.hypot(n, e, p.absolute_altitude_m - flying_alt)
                v = await first(drone.telemetry.velocity_ned())
                return err < 1.0 and math.hypot(v.north_m_s, v.east_m_s, v.down_m_s) < 0.3
            await eventually(arrived, 30.0, "arrival at the goto target")
            mode = await first(drone.telemetry.flight_mode())
            assert mode.name == "HOLD", mode
            assert await first(drone.telemetry.in_air())

    run(flow(), FLOW_TIMEOUT_S)
    assert_holding_at(truth(sitl), *GOTO_NE_M, GOTO_CLIMB_M)


def test_goto_native(shared_sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    sitl, ep = start(shared_sitl)
    target_lat, target_lon = offset_latlon(*GOTO_NE_M)

    async def flow():
        async with native_system(ep.api_url) as system:
            action = ActionAsync(system)
            telemetry = TelemetryAsync(system)
            await native_wait_healthy(telemetry)
            print("Fetching amsl altitude at home location....")
            async for terrain_info in telemetry.subscribe_home():
                absolute_altitude = terrain_info.absolute_altitude_m
                break
            assert abs(absolute_altitude - HOME[2]) < 0.1, absolute_altitude
            print("-- Arming")
            await action.arm()
            print("-- Taking off")
            await action.takeoff()
            await asyncio.sleep(0.15)
            flying_alt = absolute_altitude + GOTO_CLIMB_M
            await action.goto_location(target_lat, target_lon, flying_alt, 0)

            async def arrived():
                p = await telemetry.position()
                n, e = ned_offset_m(target_lat, target_lon, p.latitude_deg, p.longitude_deg)
                err = math.hypot(n, e, p.absolute_altitude_m - flying_alt)
                v = (await telemetry.position_velocity_ned()).velocity
                return err < 1.0 and math.hypot(v.north_m_s, v.east_m_s, v.down_m_s) < 0.3
            await eventually(arrived, 30.0, "arrival at the goto target")
            assert await telemetry.flight_mode() == FlightMode.HOLD
            assert await telemetry.in_air()

    run(flow(), FLOW_TIMEOUT_S)
    assert_holding_at(truth(sitl), *GOTO_NE_M, GOTO_CLIMB_M)


# =========================================================================== telemetry

def check_telemetry_sample(position, euler, battery, gps_info, mode_name, in_air, armed):
    """One sample of every stream, hovering at the takeoff altitude above home in HOLD."""
    n, e = ned_offset_m(HOME[0], HOME[1], position.latitude_deg, position.longitude_deg)
    assert math.hypot(n, e) < 0.5, (n, e)
    assert abs(position.relative_altitude_m - TAKEOFF_ALT_M) < 0.3, position
    # AMSL: home's height is the estimated ground at arming, within ESTIMATE_V_M of the origin's
    assert abs(position.absolute_altitude_m - (HOME[2] + TAKEOFF_ALT_M)) < 0.3 + ESTIMATE_V_M, position
    assert abs(euler.roll_deg) < 5 and abs(euler.pitch_deg) < 5, euler
    assert 0.0 < battery.remaining_percent <= 100.0 and battery.voltage_v > 5.0, battery
    assert gps_info.num_satellites >= 6 and "FIX_3D" in gps_info.fix_type.name, gps_info
    assert mode_name == "HOLD"
    assert in_air is True and armed is True


def test_telemetry_grpc(shared_sitl):
    sitl, ep = start(shared_sitl)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_wait_connected_and_healthy(drone)
            await drone.telemetry.set_rate_position(5.0)       # SET_MESSAGE_INTERVAL: must be ACCEPTED
            assert not await first(drone.telemetry.armed())
            assert not await first(drone.telemetry.in_air())
            await drone.action.arm()
            await drone.action.takeoff()

            modes = []
            async for mode in drone.telemetry.flight_mode():     # TAKEOFF while climbing, then HOLD
                modes.append(mode.name)
                if "TAKEOFF" in modes and mode.name == "HOLD":
                    break
            await asyncio.sleep(1.5)                   # let the takeoff overshoot settle
            check_telemetry_sample(
                await first(drone.telemetry.position()), await first(drone.telemetry.attitude_euler()),
                await first(drone.telemetry.battery()), await first(drone.telemetry.gps_info()),
                (await first(drone.telemetry.flight_mode())).name,
                await first(drone.telemetry.in_air()), await first(drone.telemetry.armed()))
            await drone.action.land()
            await grpc_wait_disarmed(drone)

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl), TAKEOFF_ALT_M - 0.2)


def test_telemetry_native(shared_sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    sitl, ep = start(shared_sitl)

    async def flow():
        async with native_system(ep.api_url) as system:
            action = ActionAsync(system)
            telemetry = TelemetryAsync(system)
            await native_wait_healthy(telemetry)
            await telemetry.set_rate_position(5.0)              # SET_MESSAGE_INTERVAL: must be ACCEPTED
            assert not await first(telemetry.subscribe_armed())
            assert not await first(telemetry.subscribe_in_air())
            await action.arm()
            await action.takeoff()

            modes = []
            async for mode in telemetry.subscribe_flight_mode():  # TAKEOFF while climbing, then HOLD
                modes.append(mode)
                if FlightMode.TAKEOFF in modes and mode == FlightMode.HOLD:
                    break
            await asyncio.sleep(1.5)                   # let the takeoff overshoot settle
            check_telemetry_sample(
                await first(telemetry.subscribe_position()), await first(telemetry.subscribe_attitude_euler()),
                await first(telemetry.subscribe_battery()), await first(telemetry.subscribe_gps_info()),
                (await first(telemetry.subscribe_flight_mode())).name,
                await first(telemetry.subscribe_in_air()), await first(telemetry.subscribe_armed()))
            await action.land()
            await native_wait_disarmed(telemetry)

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl), TAKEOFF_ALT_M - 0.2)


# =========================================================================== mission

# The gRPC example's three waypoints (25 m up, 30-45 m apart, 10 m/s), scaled down around home.
MISSION_NE_M = [(6.0, 0.0), (6.0, -7.0), (1.5, -7.0)]
MISSION_ALT_M = 3.0
MISSION_SPEED_M_S = 10.0
WAYPOINT_PASS_M = 2.6         # NAV_ACC_RAD (2 m) + margin: the waypoints are fly-through


def assert_flew_waypoints(rows, waypoints_ne, alt_m):
    for n, e in waypoints_ne:
        closest = min(math.dist((r["north"], r["east"], -r["down"]), (n, e, alt_m)) for r in rows)
        assert closest < WAYPOINT_PASS_M, f"never within {WAYPOINT_PASS_M} m of waypoint {(n, e, alt_m)}: {closest:.2f} m"


def test_mission_grpc(shared_sitl):
    import mavsdk_grpc as mavsdk
    from mavsdk_grpc.mission import MissionItem, MissionPlan

    assert mavsdk.System
    sitl, ep = start(shared_sitl)
    progress = []

    async def print_mission_progress(drone):
        async for mission_progress in drone.mission.mission_progress():
            print(f"Mission progress: {mission_progress.current}/{mission_progress.total}")
            progress.append((mission_progress.current, mission_progress.total))

    async def observe_is_in_air(drone, running_tasks):
        """Monitors whether the drone is flying or not and returns after landing"""
        was_in_air = False
        async for is_in_air in drone.telemetry.in_air():
            if is_in_air:
                was_in_air = is_in_air
            if was_in_air and not is_in_air:
                for task in running_tasks:
                    task.cancel()
                    try:
                        await task
                    except asyncio.CancelledError:
                        pass
                return

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            print("Waiting for drone to connect...")
            async for state in drone.core.connection_state():
                if state.is_connected:
                    break
            print_mission_progress_task = asyncio.ensure_future(print_mission_progress(drone))
            running_tasks = [print_mission_progress_task]
            termination_task = asyncio.ensure_future(observe_is_in_air(drone, running_tasks))

            mission_items = []
            for lat, lon in (offset_latlon(n, e) for n, e in MISSION_NE_M):
                mission_items.append(MissionItem(lat, lon, MISSION_ALT_M, MISSION_SPEED_M_S, True,
                                                 float('nan'), float('nan'), MissionItem.CameraAction.NONE,
                                                 float('nan'), float('nan'), float('nan'), float('nan'),
                                                 float('nan'), MissionItem.VehicleAction.NONE))
            mission_plan = MissionPlan(mission_items)
            await drone.mission.set_return_to_launch_after_mission(True)
            print("-- Uploading mission")
            await drone.mission.upload_mission(mission_plan)

            print("Waiting for drone to have a global position estimate...")
            async for health in drone.telemetry.health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    break
            print("-- Arming")
            await drone.action.arm()
            print("-- Starting mission")
            await drone.mission.start_mission()           # on the ground: implicit takeoff
            await termination_task
            assert await drone.mission.is_mission_finished()
            await grpc_wait_disarmed(drone)                  # auto-disarm after the RTL landing
            downloaded = await drone.mission.download_mission()
            assert len(downloaded.mission_items) == len(mission_items)

    run(flow(), FLOW_TIMEOUT_S)
    assert progress and progress[-1] == (3, 3), progress
    rows = truth(sitl)
    assert_flew_waypoints(rows, MISSION_NE_M, MISSION_ALT_M)
    assert max(-r["down"] for r in rows) > 25.0, "RTL did not climb to RTL_RETURN_ALT (30 m)"
    assert_took_off_and_landed(rows, MISSION_ALT_M)


def test_mission_native_with_gimbal_and_camera_items(shared_sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    sitl, ep = start(shared_sitl)
    progress = []
    cameras = [MissionItem.CameraAction.TAKE_PHOTO, MissionItem.CameraAction.START_VIDEO,
               MissionItem.CameraAction.STOP_VIDEO]

    async def flow():
        async with native_system(ep.api_url) as system:
            action = ActionAsync(system)
            mission = MissionAsync(system)
            telemetry = TelemetryAsync(system)

            async def print_mission_progress():
                async for mission_progress in mission.subscribe_mission_progress():
                    print(f"Mission progress: {mission_progress.current}/{mission_progress.total}")
                    progress.append((mission_progress.current, mission_progress.total))
            progress_task = asyncio.ensure_future(print_mission_progress())

            mission_items = []
            for (n, e), camera_action in zip(MISSION_NE_M, cameras):
                it = MissionItem()
                it.latitude_deg, it.longitude_deg = offset_latlon(n, e)
                it.relative_altitude_m = MISSION_ALT_M
                it.speed_m_s = MISSION_SPEED_M_S
                it.is_fly_through = True
                it.gimbal_pitch_deg = -45.0 if n > 3 else 0.0
                it.gimbal_yaw_deg = 30.0
                it.camera_action = camera_action
                mission_items.append(it)
            await mission.set_return_to_launch_after_mission(False)
            print("-- Uploading mission")
            await mission.upload_mission(MissionPlan(mission_items))   # gimbal/camera items: accepted

            await native_wait_healthy(telemetry)
            print("-- Arming")
            await action.arm()
            print("-- Starting mission")
            await mission.start_mission()                 # on the ground: implicit takeoff

            paused = False
            while not await mission.is_mission_finished():
                p = await mission.mission_progress()
                if not paused and p.current >= 2:
                    print("-- Pausing mission")
                    await mission.pause_mission()
                    await asyncio.sleep(0.5)
                    assert (await telemetry.flight_mode()).name == "HOLD"
                    assert await telemetry.in_air()
                    print("-- Resuming mission")
                    await mission.start_mission()
                    paused = True
                await asyncio.sleep(0.1)
            assert paused
            print("-- Mission finished, returning to launch")
            await action.return_to_launch()
            await native_wait_disarmed(telemetry, timeout_s=40.0)
            progress_task.cancel()

    run(flow(), FLOW_TIMEOUT_S)
    assert progress and progress[-1] == (3, 3), progress
    rows = truth(sitl)
    assert_flew_waypoints(rows, MISSION_NE_M, MISSION_ALT_M)
    assert_took_off_and_landed(rows, MISSION_ALT_M)


# =========================================================================== offboard

# The example's square (5 m up, 5 m north, 10 m east, 10-15 s per leg), scaled down.
SQUARE = [(0.0, 0.0, -3.0, 0.0), (3.0, 0.0, -3.0, 90.0), (3.0, 4.0, -3.0, 90.0), (0.0, 4.0, -3.0, 180.0)]
# The example's velocity legs (north, east, down m/s, yaw deg).
VELOCITY_LEGS = [(0.0, 0.0, -2.0, 0.0), (2.0, 0.0, 0.0, 90.0), (-2.0, 0.0, 0.0, 270.0),
                 (0.0, -2.0, 0.0, 90.0), (0.0, 2.0, 0.0, 90.0), (0.0, 0.0, 0.0, 180.0),
                 (0.0, 0.0, 1.0, 0.0)]
LEG_TIMEOUT_S = 20.0
"""Wall seconds per leg: about 10 s of simulated flight at speed 8 suffices; the margin
is for a loaded 2-core machine, where the simulation runs slower than asked."""


def yaw_error_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)


def at_position(pv, yaw_deg, target, tol_m=0.3, tol_yaw_deg=5.0):
    p, v = pv.position, pv.velocity
    err = math.dist((p.north_m, p.east_m, p.down_m), target[:3])
    speed = math.hypot(v.north_m_s, v.east_m_s, v.down_m_s)
    return err < tol_m and speed < 0.3 and yaw_error_deg(yaw_deg, target[3]) < tol_yaw_deg


def at_velocity(pv, yaw_deg, leg, tol_m_s=0.25, tol_yaw_deg=5.0):
    v = pv.velocity
    err = math.dist((v.north_m_s, v.east_m_s, v.down_m_s), leg[:3])
    return err < tol_m_s and yaw_error_deg(yaw_deg, leg[3]) < tol_yaw_deg


class GrpcOffboard:
    """The example calls of the gRPC generation (``drone.offboard``, ``drone.telemetry``)."""

    def __init__(self, drone, setpoint_type):
        self.drone, self.setpoint_type = drone, setpoint_type

    async def arm(self):
        await self.drone.action.arm()

    async def set(self, *values):
        kind = self.setpoint_type.__name__
        setter = self.drone.offboard.set_position_ned if kind == "PositionNedYaw" else \
            self.drone.offboard.set_velocity_ned
        await setter(self.setpoint_type(*values))

    async def start(self):
        from mavsdk_grpc.offboard import OffboardError
        try:
            await self.drone.offboard.start()
        except OffboardError as error:
            await self.drone.action.disarm()
            raise AssertionError(f"Starting offboard mode failed: {error._result.result}")

    async def stop(self):
        await self.drone.offboard.stop()

    async def land_and_wait_disarmed(self):
        await self.drone.action.land()
        await grpc_wait_disarmed(self.drone)

    async def mode(self) -> str:
        return (await first(self.drone.telemetry.flight_mode())).name

    async def position_velocity_yaw(self):
        t = self.drone.telemetry
        return await first(t.position_velocity_ned()), (await first(t.attitude_euler())).yaw_deg


class NativeOffboard:
    """The example calls of the 4.x generation (``OffboardAsync``, ``TelemetryAsync``)."""

    def __init__(self, system, setpoint_type):
        from mavsdk.asyncio.plugins.action import ActionAsync
        from mavsdk.asyncio.plugins.offboard import OffboardAsync
        from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
        self.action, self.offboard = ActionAsync(system), OffboardAsync(system)
        self.telemetry, self.setpoint_type = TelemetryAsync(system), setpoint_type

    async def arm(self):
        await self.action.arm()

    async def set(self, *values):
        kind = self.setpoint_type.__name__
        setter = self.offboard.set_position_ned if kind == "PositionNedYaw" else self.offboard.set_velocity_ned
        await setter(self.setpoint_type(*values))

    async def start(self):
        from mavsdk.asyncio.plugins.offboard import OffboardError
        try:
            await self.offboard.start()
        except OffboardError as error:
            await self.action.disarm()
            raise AssertionError(f"Starting offboard mode failed: {error}")
        assert await self.offboard.is_active()

    async def stop(self):
        await self.offboard.stop()

    async def land_and_wait_disarmed(self):
        await self.action.land()
        await native_wait_disarmed(self.telemetry)

    async def mode(self) -> str:
        return (await self.telemetry.flight_mode()).name

    async def position_velocity_yaw(self):
        return await self.telemetry.position_velocity_ned(), (await self.telemetry.attitude_euler()).yaw_deg


async def fly_offboard(client, legs, reached, settle_s: float, then_hold: bool):
    """The offboard examples' flow with either generation: arm, an initial setpoint, start,
    each leg until ``reached(position_velocity, yaw_deg, leg)``, stop, land, disarmed."""
    print("-- Arming")
    await client.arm()
    print("-- Setting initial setpoint")
    await client.set(0.0, 0.0, 0.0, 0.0)
    print("-- Starting offboard")
    await client.start()
    for leg in legs:
        print(f"-- Leg {leg}")
        await client.set(*leg)
        await asyncio.sleep(settle_s)

        async def arrived():
            return reached(*await client.position_velocity_yaw(), leg)
        await eventually(arrived, LEG_TIMEOUT_S, f"offboard leg {leg}")
        assert await client.mode() == "OFFBOARD"
    print("-- Stopping offboard")
    await client.stop()
    if then_hold:
        await asyncio.sleep(0.2)
        assert await client.mode() == "HOLD"
    print("-- Landing")
    await client.land_and_wait_disarmed()


def offboard_flow(shared_sitl, generation: str, kind: str):
    """Fly ``kind`` ("position" or "velocity") offboard with ``generation`` ("grpc" or
    "native"); the true trajectory."""
    sitl, ep = start(shared_sitl)
    position = kind == "position"
    legs, reached = (SQUARE, at_position) if position else (VELOCITY_LEGS, at_velocity)
    settle_s = 0.3 if position else 0.1

    async def flow():
        if generation == "grpc":
            from mavsdk_grpc.offboard import PositionNedYaw, VelocityNedYaw
            async with grpc_drone(ep.api_url) as drone:
                await grpc_wait_connected_and_healthy(drone)
                client = GrpcOffboard(drone, PositionNedYaw if position else VelocityNedYaw)
                await fly_offboard(client, legs, reached, settle_s, then_hold=position)
        else:
            from mavsdk.asyncio.plugins.offboard import PositionNedYaw, VelocityNedYaw
            async with native_system(ep.api_url) as system:
                client = NativeOffboard(system, PositionNedYaw if position else VelocityNedYaw)
                await native_wait_healthy(client.telemetry)
                await fly_offboard(client, legs, reached, settle_s, then_hold=position)

    run(flow(), FLOW_TIMEOUT_S)
    return truth(sitl)


@pytest.mark.parametrize("generation", ["grpc", "native"])
def test_offboard_position_ned(shared_sitl, generation):
    rows = offboard_flow(shared_sitl, generation, "position")
    assert max(-r["down"] for r in rows) > 2.7
    last = rows[-1]
    assert last["landed"] == 1.0 and math.dist((last["north"], last["east"]), SQUARE[-1][:2]) < 0.5 + ESTIMATE_H_M, last


@pytest.mark.parametrize("generation", ["grpc", "native"])
def test_offboard_velocity_ned(shared_sitl, generation):
    rows = offboard_flow(shared_sitl, generation, "velocity")
    assert max(-r["down"] for r in rows) > 1.0
    assert rows[-1]["landed"] == 1.0
