"""The official MAVSDK-Python examples' flows against the SITL, with both client generations.

Each test starts a fresh SITL on free ports (``start_sitl``), runs the example's calls in the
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

from .mavsdk_support import (HOME, eventually, first, grpc_drone, native_system, ned_offset_m,
                             offset_latlon, read_record, run)

SPEED = "8"
TAKEOFF_ALT_M = 2.5          # MIS_TAKEOFF_ALT default
FLOW_TIMEOUT_S = 90.0


def start(start_sitl, tmp_path, speed: str = SPEED):
    record = tmp_path / "truth.csv"
    sitl, ep = start_sitl(speed=speed, record=record)
    return sitl, ep, record


def truth(sitl, record):
    """Stop the SITL (flushes the record) and return the true trajectory."""
    sitl.stop()
    return read_record(record)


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


def assert_took_off_and_landed(rows, min_alt_m: float, horizontal_m: float = 0.5):
    top = max(-r["down"] for r in rows)
    assert top > min_alt_m, f"climbed only to {top:.2f} m"
    last = rows[-1]
    assert last["landed"] == 1.0 and -last["down"] < 0.1, f"not on the ground at the end: {last}"
    assert math.hypot(last["north"], last["east"]) < horizontal_m, f"landed away from home: {last}"


# =========================================================================== takeoff_and_land

def test_takeoff_and_land_grpc(start_sitl, tmp_path):
    sitl, ep, record = start(start_sitl, tmp_path)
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

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl, record), TAKEOFF_ALT_M - 0.2)


def test_takeoff_and_land_native(start_sitl, tmp_path):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    sitl, ep, record = start(start_sitl, tmp_path)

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
            await asyncio.sleep(1.5)
            assert await telemetry.in_air()
            alt = (await telemetry.position()).relative_altitude_m
            assert abs(alt - TAKEOFF_ALT_M) < 0.3, alt
            print("-- Landing")
            await action.land()
            await native_wait_disarmed(telemetry)
            assert not await telemetry.in_air()

    run(flow(), FLOW_TIMEOUT_S)
    assert_took_off_and_landed(truth(sitl, record), TAKEOFF_ALT_M - 0.2)


# =========================================================================== goto

GOTO_NE_M = (6.0, -4.0)       # the example flies ~190 m west; a short hop keeps the test fast
GOTO_CLIMB_M = 4.0            # the example: home AMSL + 20 m


def assert_holding_at(rows, north, east, alt, tol_m=1.0):
    last = rows[-1]
    err = math.dist((last["north"], last["east"], -last["down"]), (north, east, alt))
    assert err < tol_m, f"true position {last} is {err:.2f} m from the goto target"


def test_goto_grpc(start_sitl, tmp_path):
    sitl, ep, record = start(start_sitl, tmp_path)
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
    assert_holding_at(truth(sitl, record), *GOTO_NE_M, GOTO_CLIMB_M)


def test_goto_native(start_sitl, tmp_path):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    sitl, ep, record = start(start_sitl, tmp_path)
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
    assert_holding_at(truth(sitl, record), *GOTO_NE_M, GOTO_CLIMB_M)


# =========================================================================== telemetry

def check_telemetry_sample(position, euler, battery, gps_info, mode_name, in_air, armed):
    """One sample of every stream, hovering at the takeoff altitude above home in HOLD."""
    n, e = ned_offset_m(HOME[0], HOME[1], position.latitude_deg, position.longitude_deg)
    assert math.hypot(n, e) < 0.5, (n, e)
    assert abs(position.relative_altitude_m - TAKEOFF_ALT_M) < 0.3, position
    assert abs(position.absolute_altitude_m - (HOME[2] + TAKEOFF_ALT_M)) < 0.3, position
    assert abs(euler.roll_deg) < 5 and abs(euler.pitch_deg) < 5, euler
    assert 0.0 < battery.remaining_percent <= 100.0 and battery.voltage_v > 5.0, battery
    assert gps_info.num_satellites >= 6 and "FIX_3D" in gps_info.fix_type.name, gps_info
    assert mode_name == "HOLD"
    assert in_air is True and armed is True


def test_telemetry_grpc(start_sitl, tmp_path):
    sitl, ep, record = start(start_sitl, tmp_path)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_wait_connected_and_healthy(drone)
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
    assert_took_off_and_landed(truth(sitl, record), TAKEOFF_ALT_M - 0.2)


def test_telemetry_native(start_sitl, tmp_path):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import FlightMode, TelemetryAsync

    sitl, ep, record = start(start_sitl, tmp_path)

    async def flow():
        async with native_system(ep.api_url) as system:
            action = ActionAsync(system)
            telemetry = TelemetryAsync(system)
            await native_wait_healthy(telemetry)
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
    assert_took_off_and_landed(truth(sitl, record), TAKEOFF_ALT_M - 0.2)
