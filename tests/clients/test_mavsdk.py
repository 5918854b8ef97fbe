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
