"""``sectorpilot offboard FILE.csv``: stream a setpoint file through offboard position control.

The file is ``t,north,east,down,yaw`` (yaw in degrees; :func:`autopilot.flights.parse_setpoint_csv`,
the same format as ``sectorpilot verify --flight FILE``): each row holds from its t to the
next, the last row's t ends the flight. The command arms if needed, starts offboard (on
the ground or in the air), sends the setpoint of the moment at the file's timing, holds the
last point for ``--hold`` seconds, then stops offboard (the vehicle goes to Hold).

The file's clock is the vehicle's (``--clock vehicle``, the default): the time since boot
stamped on its ATTITUDE messages, i.e. simulation time in SITL, so the file is flown at
the right pace at any ``sectorpilot sitl --speed``, even ``max``. ``--clock wall`` uses this
computer's clock instead, ``--speed N`` times faster.
"""

from __future__ import annotations

import argparse
import asyncio
import bisect
import math
import time
from pathlib import Path

from .modes import mavsdk_mode_name
from .vehicle_link import VehicleError, add_link_args, connect, file_clock, first, run_flow, say

SEND_PERIOD_S = 0.05          # wall clock; MAVSDK also re-sends the last setpoint at 20 Hz


def add_parser(sub) -> None:
    p = sub.add_parser(
        "offboard", help="fly a t,north,east,down,yaw setpoint CSV through offboard position control",
        description="Arm, start offboard, follow the CSV's setpoints at the file's timing, hold the "
                    "last point, stop offboard (-> Hold). t in s, north/east/down in m from home, "
                    "yaw in degrees.")
    p.add_argument("file", type=Path, metavar="FILE.csv", help="CSV with a header t,north,east,down,yaw")
    add_link_args(p)
    p.add_argument("--clock", choices=("vehicle", "wall"), default="vehicle",
                   help="time base of the file: the vehicle's time since boot (simulation time in "
                        "SITL) or this computer's clock (default: vehicle)")
    p.add_argument("--speed", type=float, default=1.0, metavar="N",
                   help="with --clock wall: play the file N times faster (default: 1)")
    p.add_argument("--hold", type=float, default=3.0, metavar="S",
                   help="hold the last point S seconds of file time before stopping (default: 3)")
    p.add_argument("--land", action="store_true", help="land (and wait for the disarm) after stopping")
    p.set_defaults(run=run)


def step_function(times, points, yaws_rad):
    def setpoint(t: float):
        i = max(bisect.bisect_right(times, t) - 1, 0)
        return points[i], yaws_rad[i]
    return setpoint


async def fly_setpoints(vehicle, setpoint, duration_s: float, speed: float, hold_s: float,
                        timeout_s: float, label: str = "setpoints", clock: str = "vehicle") -> dict:
    """Arm, offboard, follow ``setpoint(t) -> ((n, e, d), yaw_rad)`` for ``duration_s`` of file time
    (played ``speed`` times faster), hold the last point ``hold_s``, stop -> Hold. Returns stats."""
    from mavsdk.asyncio.plugins.offboard import OffboardError, PositionNedYaw

    t, offboard = vehicle.telemetry, vehicle.offboard
    await first(t.subscribe_position_velocity_ned(), timeout_s, "local position")
    await first(t.subscribe_flight_mode(), timeout_s, "flight mode")
    await first(t.subscribe_armed(), timeout_s, "armed state")

    def sp(tf: float) -> PositionNedYaw:
        (n, e, d), yaw = setpoint(tf)
        return PositionNedYaw(float(n), float(e), float(d), math.degrees(yaw))

    if not await t.armed():
        say("arming")
        await vehicle.action.arm()
    await offboard.set_position_ned(sp(0.0))
    say("starting offboard")
    try:
        await offboard.start()
    except OffboardError as exc:
        raise VehicleError(f"the vehicle refused offboard: {exc}") from None

    now_s = await file_clock(t, timeout_s, clock, speed)
    end = duration_s + hold_s
    next_print, sq_err, n_err, max_err = 0.0, 0.0, 0, 0.0
    last_mode_ok = time.monotonic()
    while True:
        tf = await now_s()
        if tf >= end:
            break
        target = sp(min(tf, duration_s))
        await offboard.set_position_ned(target)
        pv = await t.position_velocity_ned()
        p = pv.position
        err = math.dist((p.north_m, p.east_m, p.down_m), (target.north_m, target.east_m, target.down_m))
        sq_err, n_err, max_err = sq_err + err * err, n_err + 1, max(max_err, err)
        mode = (await t.flight_mode()).name
        if mode == "OFFBOARD":
            last_mode_ok = time.monotonic()
        elif time.monotonic() - last_mode_ok > 1.0:
            raise VehicleError(f"the vehicle left offboard ({mode}) at t = {tf:.1f} s of {label}")
        if tf >= next_print:
            say(f"  t {tf:6.1f}/{duration_s:g} s  setpoint N {target.north_m:5.2f} E {target.east_m:5.2f} "
                f"D {target.down_m:5.2f} yaw {target.yaw_deg:6.1f}  at N {p.north_m:5.2f} "
                f"E {p.east_m:5.2f} D {p.down_m:5.2f}  error {err:4.2f} m  {mode}")
            next_print += max(duration_s / 20.0, 1.0)
        await asyncio.sleep(SEND_PERIOD_S)
    say("stopping offboard")
    await offboard.stop()

    async def holding():
        return mavsdk_mode_name(await t.flight_mode()) == "Hold"
    deadline = time.monotonic() + timeout_s
    while not await holding():
        if time.monotonic() > deadline:
            raise VehicleError("the vehicle did not switch to Hold after offboard stopped")
        await asyncio.sleep(0.05)
    rms = math.sqrt(sq_err / n_err) if n_err else math.nan
    say(f"done: {label} flown, now Hold (distance to the setpoint: rms {rms:.2f} m, max {max_err:.2f} m)")
    return {"rms_m": rms, "max_m": max_err}


def run(args: argparse.Namespace) -> int:
    from autopilot.flights import FlightError, parse_setpoint_csv

    from .cli import UsageError, read_text

    text = read_text(args.file)
    try:
        times, points, yaws = parse_setpoint_csv(text, str(args.file))
    except FlightError as exc:
        raise UsageError(str(exc)) from None
    for name, value in (("--speed", args.speed), ("--hold", args.hold + 1.0)):
        if not (math.isfinite(value) and value > 0):
            raise UsageError(f"{name} must be a positive number")
    setpoint = step_function(times, points, yaws)

    async def flow():
        async with connect(args.connect, args.timeout) as vehicle:
            say(f"{args.file}: {len(times)} setpoints over {times[-1]:g} s"
                + (f", played {args.speed:g}x" if args.clock == "wall" and args.speed != 1 else ""))
            await fly_setpoints(vehicle, setpoint, times[-1], args.speed, args.hold, args.timeout,
                                args.file.name, args.clock)
            if args.land:
                say("landing")
                await vehicle.action.land()
                from .fly_cmd import State, wait_disarmed_on_ground
                await wait_disarmed_on_ground(vehicle, State(vehicle), 120.0, "the landing")
                say("landed and disarmed")
        return 0
    return run_flow(flow(), "offboard")
