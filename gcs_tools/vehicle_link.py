"""The ground tools' connection to the vehicle: MAVSDK 4.x (asyncio, in process).

Shared by ``sectorpilot status``, ``fly``, ``mission`` and ``offboard``:

* :func:`add_link_args` adds ``--connect URL`` and ``--timeout S`` (how long to
  wait for the vehicle's heartbeat);
* :func:`connect` finds the autopilot on that URL and yields a :class:`Vehicle`
  with the plugins; no autopilot within ``--timeout`` -> :class:`UsageError`
  (one line, exit 2);
* :func:`run_flow` runs a command's coroutine and turns a failed or timed-out
  operation (:class:`VehicleError`, MAVSDK's errors) into one line on stderr
  and exit status 1.

Progress for people goes to stderr (:func:`say`), so that stdout stays clean
for ``--json``.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import math
import os
import sys
import time
from dataclasses import dataclass

DEFAULT_URL = "udpin://0.0.0.0:14540"
DEFAULT_TIMEOUT_S = 10.0


class VehicleError(Exception):
    """The vehicle refused or did not finish something: one line, exit status 1."""


def add_link_args(p: argparse.ArgumentParser, timeout_s: float = DEFAULT_TIMEOUT_S) -> None:
    p.add_argument("--connect", default=DEFAULT_URL, metavar="URL",
                   help=f"MAVSDK connection URL of the vehicle (default: {DEFAULT_URL}, "
                        "the SITL's API port)")
    p.add_argument("--timeout", type=float, default=timeout_s, metavar="S",
                   help=f"seconds to wait for the vehicle to answer (default: {timeout_s:g})")


def say(text: str) -> None:
    print(text, file=sys.stderr, flush=True)


@dataclass
class Vehicle:
    system: object
    telemetry: object
    action: object
    mission_raw: object
    offboard: object
    system_id: int
    url: str

    async def mavlink_direct(self):
        """MavlinkDirect with the sectorpilot dialect loaded (SECTOR_STABILITY_STATUS)."""
        from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync

        from autopilot.mavlink.dialect import xml_text

        direct = MavlinkDirectAsync(self.system)
        await direct.load_custom_xml(xml_text())
        return direct


def _quiet_mavsdk() -> None:
    """MAVSDK's own log lines (version, discovery) would drown the tools' one-line
    messages; SECTORPILOT_MAVSDK_LOG=1 keeps them."""
    if os.environ.get("SECTORPILOT_MAVSDK_LOG"):
        return
    from mavsdk.logging import log_subscribe
    log_subscribe(lambda level, message, file, line: True)


@contextlib.asynccontextmanager
async def connect(url: str, timeout_s: float):
    """The first autopilot on ``url``, within ``timeout_s`` wall seconds."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.exceptions import MavsdkConnectionError
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync
    from mavsdk.asyncio.plugins.offboard import OffboardAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    from .cli import UsageError

    _quiet_mavsdk()
    if timeout_s <= 0 or not math.isfinite(timeout_s):
        raise UsageError(f"--timeout must be a positive number of seconds, not {timeout_s:g}")
    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as sdk:
        try:
            await sdk.add_any_connection(url)
        except MavsdkConnectionError as exc:
            raise UsageError(f"cannot open {url}: {exc}") from None

        async def pick():
            for system in await sdk.get_systems():
                if await system.has_autopilot() and await system.is_connected():
                    return system
            return None

        deadline = time.monotonic() + timeout_s
        system = None
        while system is None and time.monotonic() < deadline:
            system = await pick()
            if system is None:
                await asyncio.sleep(0.05)
        if system is None:
            raise UsageError(f"no vehicle answered on {url} within {timeout_s:g} s "
                             "(is the SITL running? see --connect)")
        vehicle = Vehicle(system, TelemetryAsync(system), ActionAsync(system),
                          MissionRawAsync(system), OffboardAsync(system),
                          await system.get_system_id(), url)
        yield vehicle


def run_flow(coro, command: str) -> int:
    """Run one command's coroutine; failures become one line on stderr."""
    from mavsdk.exceptions import MavsdkError

    from .cli import UsageError

    try:
        return asyncio.run(coro) or 0
    except UsageError:
        raise
    except VehicleError as exc:
        print(f"sectorpilot {command}: {exc}", file=sys.stderr)
        return 1
    except MavsdkError as exc:
        print(f"sectorpilot {command}: the vehicle refused: {exc}", file=sys.stderr)
        return 1


async def first(stream, timeout_s: float, what: str):
    """The next value of a MAVSDK subscription, within ``timeout_s``."""
    async def get():
        async for value in stream:
            return value
    try:
        return await asyncio.wait_for(get(), timeout_s)
    except asyncio.TimeoutError:
        raise VehicleError(f"no {what} from the vehicle within {timeout_s:g} s") from None


async def wait_until(probe, timeout_s: float, what: str, progress=None, period_s: float = 0.1):
    """Poll ``await probe()`` until truthy; ``progress(value)`` prints about once a second."""
    deadline = time.monotonic() + timeout_s
    last_print = 0.0
    while True:
        value = await probe()
        if value:
            return value
        now = time.monotonic()
        if progress is not None and now - last_print >= 1.0:
            progress()
            last_print = now
        if now >= deadline:
            raise VehicleError(f"timed out after {timeout_s:g} s waiting for {what}")
        await asyncio.sleep(period_s)


async def file_clock(telemetry, timeout_s: float, clock: str = "vehicle", speed: float = 1.0):
    """``now_s()``: seconds since this call on a file's clock, the vehicle's (``clock``
    "vehicle": the time since boot stamped on its ATTITUDE, simulation time in SITL, so a
    file plays at the right pace at any SITL ``--speed``) or this computer's ("wall"),
    ``speed`` times faster."""
    if clock != "vehicle":
        w0 = time.monotonic()

        async def wall_s() -> float:
            return (time.monotonic() - w0) * speed
        return wall_s

    async def vehicle_s() -> float:
        return (await telemetry.attitude_euler()).timestamp_us * 1e-6

    await first(telemetry.subscribe_attitude_euler(), timeout_s, "attitude")
    v0 = await vehicle_s()
    if v0 <= 0.0:
        raise VehicleError("the vehicle's ATTITUDE carries no time: use --clock wall")

    async def since_s() -> float:
        return await vehicle_s() - v0
    return since_s


def yaw_error_deg(a: float, b: float) -> float:
    return abs((a - b + 180.0) % 360.0 - 180.0)
