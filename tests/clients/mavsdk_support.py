"""Helpers for tests that fly the SITL with MAVSDK client code written as the official examples.

Both client generations are covered:

* gRPC: ``import mavsdk_grpc as mavsdk`` (mavsdk-grpc 4.0.5; spawns ``mavsdk_server`` as a child of
  the test process, on a free gRPC port, killed in :func:`grpc_drone`);
* native 4.x: ``from mavsdk.asyncio import Mavsdk, ...`` (mavsdk 4.1.0, in-process).
"""

from __future__ import annotations

import asyncio
import contextlib
import csv
import socket
import time
from pathlib import Path

from mavkit.geo import PX4_SITL_HOME, geodetic_to_ned, ned_to_geodetic

CONNECT_TIMEOUT_S = 30.0
HOME = PX4_SITL_HOME


def free_tcp_port() -> int:
    """A TCP port nobody listens on right now (for mavsdk_server's gRPC, never 50051)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def ned_offset_m(lat0: float, lon0: float, lat: float, lon: float) -> tuple[float, float]:
    """North, east metres of (lat, lon) from (lat0, lon0) (the vehicle's flat earth)."""
    return geodetic_to_ned(lat, lon, 0.0, (lat0, lon0, 0.0))[:2]


def offset_latlon(north_m: float, east_m: float, lat0: float = HOME[0], lon0: float = HOME[1]):
    return ned_to_geodetic(north_m, east_m, 0.0, (lat0, lon0, 0.0))[:2]


def run(coro, timeout_s: float):
    """Run one client flow with a hard wall-clock bound."""
    async def bounded():
        return await asyncio.wait_for(coro, timeout_s)
    return asyncio.run(bounded())


async def eventually(probe, timeout_s: float, what: str, period_s: float = 0.05):
    """Poll the async ``probe()`` until it returns a truthy value; the last value is in the error."""
    deadline = time.monotonic() + timeout_s
    last = None
    while time.monotonic() < deadline:
        last = await probe()
        if last:
            return last
        await asyncio.sleep(period_s)
    raise AssertionError(f"{what}: not within {timeout_s} s (last probe: {last!r})")


async def first(stream):
    """First value of an async generator (as the examples' ``async for ...: break``)."""
    async for value in stream:
        return value
    raise AssertionError("stream ended")


@contextlib.asynccontextmanager
async def grpc_drone(api_url: str):
    """gRPC generation: ``System(port=free)`` + bounded ``connect()``; mavsdk_server always killed."""
    import mavsdk_grpc as mavsdk

    drone = mavsdk.System(port=free_tcp_port())
    try:
        await asyncio.wait_for(drone.connect(system_address=api_url), CONNECT_TIMEOUT_S)
        yield drone
    finally:
        proc = drone._server_process
        drone._stop_mavsdk_server()
        if proc is not None:
            proc.wait(timeout=10)


@contextlib.asynccontextmanager
async def native_system(api_url: str):
    """4.x generation: Mavsdk as ground station, the system found as the official examples do
    (``on_new_system`` + ``has_autopilot`` + ``is_connected``)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        await m.add_any_connection(api_url)

        async def pick():
            for system in await m.get_systems():
                if await system.has_autopilot() and await system.is_connected():
                    return system
            return None

        async def discover():
            found = await pick()          # already discovered before we subscribed
            if found is not None:
                return found
            async for _ in m.on_new_system():
                found = await pick()
                if found is not None:
                    return found
        system = await asyncio.wait_for(discover(), CONNECT_TIMEOUT_S)
        yield system


def read_record(path: Path) -> list[dict[str, float]]:
    """The simulator's true trajectory (``SitlOptions(record=...)``), complete once stopped."""
    with open(path, newline="") as f:
        return [{k: float(v) for k, v in row.items()} for row in csv.DictReader(f)]
