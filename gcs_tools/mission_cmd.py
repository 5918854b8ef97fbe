"""``sectorpilot mission run|upload|download|clear``: missions from QGroundControl ``.plan``
files and MAVLink ``QGC WPL 110`` waypoint files, through MAVSDK's MissionRaw (commands,
frames and params reach the vehicle unchanged). See :mod:`gcs_tools.missionfile` for the
formats and the WPL home-row rule."""

from __future__ import annotations

import argparse
import asyncio
import math
import time
from pathlib import Path

from .vehicle_link import VehicleError, add_link_args, connect, first, run_flow, say


def add_parser(sub) -> None:
    p = sub.add_parser(
        "mission", help="run, upload, download or clear a mission (.plan or QGC WPL 110 files)",
        description="Missions over the MAVLink mission protocol (MAVSDK MissionRaw).")
    acts = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    def action(name: str, help_text: str) -> argparse.ArgumentParser:
        a = acts.add_parser(name, help=help_text, description=help_text)
        add_link_args(a)
        a.set_defaults(run=run)
        return a

    home_help = ("WPL row 0: auto drops it when it is an ArduPilot home row (seq 0, current 1, "
                 "NAV_WAYPOINT, frame 0, at the vehicle's home), skip always drops it, keep never "
                 "(default: auto)")
    r = action("run", "upload a mission, arm, start it and follow it item by item until it is done "
                      "(landed and disarmed, or the last item reached)")
    r.add_argument("file", type=Path, metavar="FILE", help=".plan or QGC WPL file")
    r.add_argument("--wpl-home", choices=("auto", "skip", "keep"), default="auto", help=home_help)
    r.add_argument("--max-wait", type=float, default=1800.0, metavar="S",
                   help="give up after S seconds of flying (default: 1800)")
    u = action("upload", "upload a mission without starting it")
    u.add_argument("file", type=Path, metavar="FILE", help=".plan or QGC WPL file")
    u.add_argument("--wpl-home", choices=("auto", "skip", "keep"), default="auto", help=home_help)
    d = action("download", "download the vehicle's mission into FILE (.plan, else QGC WPL 110)")
    d.add_argument("file", type=Path, metavar="FILE", help="output: *.plan -> JSON plan, else WPL")
    action("clear", "clear the vehicle's mission")


def _load(args):
    from .cli import UsageError
    from .missionfile import MissionFileError, read_mission
    try:
        return read_mission(args.file)
    except MissionFileError as exc:
        raise UsageError(str(exc)) from None


async def _home(vehicle, timeout_s: float) -> tuple[float, float, float]:
    h = await first(vehicle.telemetry.subscribe_home(), timeout_s, "home position")
    return h.latitude_deg, h.longitude_deg, h.absolute_altitude_m


async def _upload(vehicle, args, items) -> list:
    from .missionfile import drop_home_row
    if args.wpl_home != "keep" and not str(args.file).lower().endswith(".plan"):
        items, dropped = drop_home_row(items, await _home(vehicle, args.timeout), args.wpl_home)
        if dropped:
            say("WPL row 0 is a home row: not uploaded")
    say(f"uploading {len(items)} item(s) from {args.file}")
    try:
        await vehicle.mission_raw.upload_mission([it.to_raw(i) for i, it in enumerate(items)])
    except Exception as exc:
        raise VehicleError(f"the vehicle refused the mission: {exc}") from None
    return items


async def mission_run(vehicle, args, items) -> None:
    t, mr = vehicle.telemetry, vehicle.mission_raw
    items = await _upload(vehicle, args, items)
    await first(t.subscribe_armed(), args.timeout, "armed state")
    if not await t.armed():
        say("arming")
        await vehicle.action.arm()
    say("starting the mission")
    await mr.start_mission()
    ends_on_ground = any(it.ends_on_ground for it in items)
    deadline = time.monotonic() + args.max_wait
    last_current, was_in_air, last_print = None, False, 0.0
    while True:
        progress = await mr.mission_progress()
        armed, in_air = await t.armed(), await t.in_air()
        was_in_air = was_in_air or in_air
        if progress.current != last_current and progress.total:
            last_current = progress.current
            if progress.current < progress.total:
                it = items[progress.current] if progress.current < len(items) else None
                say(f"item {progress.current + 1}/{progress.total}"
                    + (f": command {it.command} frame {it.frame}" if it else ""))
        finished = progress.total > 0 and progress.current >= progress.total
        if not ends_on_ground and (finished or await mr.is_mission_finished()):
            say(f"mission finished ({progress.total} items), holding")
            return
        if was_in_air and not armed and (await t.landed_state()).name == "ON_GROUND":
            say(f"mission complete: landed and disarmed ({progress.current}/{progress.total})")
            return
        now = time.monotonic()
        if now - last_print >= 2.0:
            pv = await t.position_velocity_ned()
            p = pv.position
            say(f"  {(await t.flight_mode()).name:<16} N {p.north_m:7.2f} E {p.east_m:7.2f} "
                f"alt {-p.down_m:6.2f} m")
            last_print = now
        if now > deadline:
            raise VehicleError(f"timed out after {args.max_wait:g} s: the mission is at item "
                               f"{progress.current + 1}/{progress.total}")
        await asyncio.sleep(0.1)


async def mission_download(vehicle, args) -> None:
    from .missionfile import Item, to_plan, to_wpl
    raw = await vehicle.mission_raw.download_mission()
    items = [Item.from_raw(r) for r in raw]
    text = (to_plan(items, await _home(vehicle, args.timeout))
            if str(args.file).lower().endswith(".plan") else to_wpl(items))
    args.file.write_text(text, encoding="utf-8")
    say(f"wrote {len(items)} item(s) to {args.file}")


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError

    items = _load(args) if args.action in ("run", "upload") else None
    if args.action == "run" and not (args.max_wait > 0 and math.isfinite(args.max_wait)):
        raise UsageError(f"--max-wait must be a positive number of seconds, not {args.max_wait:g}")
    if args.action == "download":
        parent = args.file.resolve().parent
        if not parent.is_dir():
            raise UsageError(f"{args.file}: no such directory {parent}")

    async def flow():
        async with connect(args.connect, args.timeout) as vehicle:
            if args.action == "run":
                await mission_run(vehicle, args, items)
            elif args.action == "upload":
                await _upload(vehicle, args, items)
                say("uploaded")
            elif args.action == "download":
                await mission_download(vehicle, args)
            else:
                await vehicle.mission_raw.clear_mission()
                say("mission cleared")
        return 0
    return run_flow(flow(), f"mission {args.action}")
