"""``sectorpilot fly``: one manoeuvre at a time, each waited for.

``takeoff [--alt M]``, ``goto NORTH EAST DOWN [--yaw DEG]`` (metres from home,
the vehicle's local NED origin), ``goto --lat --lon --alt`` (alt AMSL),
``hold``, ``land``, ``rtl``, ``arm``, ``disarm``, and ``manual`` (sticks from a
keyboard or a ``t,x,y,z,r`` file, :mod:`gcs_tools.fly_manual`). Each returns 0 once the
vehicle has done it (at the altitude or the point within ``--tolerance`` and
settled; landed and disarmed; in the mode), or prints one line and returns 1
after ``--max-wait`` seconds. goto is flown as DO_REPOSITION (MAVSDK
``goto_location``): the vehicle flies there in Hold and stays, so nothing has
to keep streaming after the command exits. Progress lines (stderr) also say the
failsafe in force and the injected failures (the vehicle's FAILSAFE_STATUS) as
soon as they change.
"""

from __future__ import annotations

import argparse
import asyncio
import json
import math

from .fly_manual import add_arguments as add_manual_arguments
from .fly_manual import run_manual
from .modes import mavsdk_mode_name
from .status_cmd import failsafe_line, failsafe_summary
from .vehicle_link import VehicleError, add_link_args, connect, run_flow, say, wait_until, yaw_error_deg

SETTLED_SPEED_M_S = 0.3
DEFAULT_WAIT_S = {"takeoff": 60.0, "goto": 120.0, "hold": 15.0, "land": 120.0, "rtl": 300.0,
                  "arm": 15.0, "disarm": 15.0, "manual": 120.0}


def add_parser(sub) -> None:
    p = sub.add_parser(
        "fly", help="fly the vehicle: takeoff, goto, hold, land, rtl, arm, disarm, manual",
        description="Send one command to the vehicle and wait until it has done it "
                    "(exit 0) or --max-wait expires (exit 1). Progress goes to stderr.")
    acts = p.add_subparsers(dest="action", metavar="ACTION", required=True)

    def action(name: str, help_text: str) -> argparse.ArgumentParser:
        a = acts.add_parser(name, help=help_text, description=help_text)
        add_link_args(a)
        a.add_argument("--max-wait", type=float, default=DEFAULT_WAIT_S[name], metavar="S",
                       help=f"give up after S seconds (default: {DEFAULT_WAIT_S[name]:g})")
        a.set_defaults(run=run)
        return a

    t = action("takeoff", "arm if needed, take off and wait at the takeoff altitude")
    t.add_argument("--alt", type=float, metavar="M",
                   help="altitude above home (sets MIS_TAKEOFF_ALT; default: the vehicle's)")
    t.add_argument("--tolerance", type=float, default=0.3, metavar="M",
                   help="altitude tolerance (default: 0.3)")
    g = action("goto", "fly to a point (NED metres from home, or --lat --lon --alt) and hold there")
    g.add_argument("ned", nargs="*", type=float, metavar="NORTH EAST DOWN",
                   help="metres from home, down negative up (e.g. 5 -3 -4 is 4 m up)")
    g.add_argument("--lat", type=float, help="latitude, degrees")
    g.add_argument("--lon", type=float, help="longitude, degrees")
    g.add_argument("--alt", type=float, help="altitude AMSL, metres")
    g.add_argument("--yaw", type=float, metavar="DEG", help="heading at the point (default: keep)")
    g.add_argument("--tolerance", type=float, default=0.5, metavar="M",
                   help="arrival radius (default: 0.5)")
    action("hold", "stop and hold the position (Hold mode)")
    action("land", "land where the vehicle is; wait until landed and disarmed")
    action("rtl", "return to launch, land; wait until landed and disarmed")
    action("arm", "arm the motors (the vehicle disarms by itself after COM_DISARM_PRFLT on the ground)")
    action("disarm", "disarm the motors (refused in the air)")
    m = action("manual", "fly with sticks (MANUAL_CONTROL) in Position, Altitude or Stabilized mode, "
                         "from the keyboard or a t,x,y,z,r file")
    m.set_defaults(run=run_manual)
    add_manual_arguments(m)


class FailsafeWatch:
    """The vehicle's FAILSAFE_STATUS as it comes (MavlinkDirect, in the background); says a
    change of the failsafe or of the injected failures at once."""

    def __init__(self, vehicle):
        self.vehicle = vehicle
        self.latest: dict | None = None
        self._task = None

    async def start(self, wait_s: float = 2.0) -> None:
        """Subscribe, and wait up to ``wait_s`` for the first status (said if not quiet)."""
        direct = await self.vehicle.mavlink_direct()
        self._first = asyncio.Event()
        self._task = asyncio.ensure_future(self._watch(direct))
        try:
            await asyncio.wait_for(self._first.wait(), wait_s)
        except asyncio.TimeoutError:
            pass                # a vehicle without the dialect's message: no failsafe lines

    async def _watch(self, direct) -> None:
        async for msg in direct.subscribe_message("FAILSAFE_STATUS"):
            if msg.system_id != self.vehicle.system_id:
                continue
            fs = failsafe_summary(json.loads(msg.fields_json))
            before = self.latest
            self.latest = fs
            self._first.set()
            if before is None or _said(before) != _said(fs):
                if before is not None or fs["action"] != "none" or fs["failures"]:
                    say(f"  failsafe: {failsafe_line(fs)}"
                        + (f"; failures: {', '.join(fs['failures'])}" if fs["failures"] else ""))

    def stop(self) -> None:
        if self._task is not None:
            self._task.cancel()


def _said(fs: dict) -> tuple:
    return fs["action"], fs["delayed_action"], fs["cause"], fs["user_takeover"], tuple(fs["failures"])


class State:
    """The latest telemetry, read with the plugins' polled getters. ``ned`` is the position in
    metres from home (north, east, down), as ``goto`` takes it: home is where PX4 put it at
    arming, which is not the estimator's local origin (LOCAL_POSITION_NED's), off it by
    however far the estimate had wandered by then."""

    def __init__(self, vehicle):
        self.t = vehicle.telemetry

    async def read(self):
        t = self.t
        from mavkit.geo import geodetic_to_ned
        self.pv = await t.position_velocity_ned()
        self.pos = await t.position()
        h = await t.home()
        self.armed = await t.armed()
        self.in_air = await t.in_air()
        self.landed = (await t.landed_state()).name
        self.mode = mavsdk_mode_name(await t.flight_mode())
        self.yaw = (await t.attitude_euler()).yaw_deg
        v, p = self.pv.velocity, self.pos
        self.ned = geodetic_to_ned(p.latitude_deg, p.longitude_deg, p.absolute_altitude_m,
                                   (h.latitude_deg, h.longitude_deg, h.absolute_altitude_m))
        self.speed = math.hypot(v.north_m_s, v.east_m_s, v.down_m_s)
        return self

    def line(self) -> str:
        n, e, d = self.ned
        return (f"  {self.mode:<16} {'armed' if self.armed else 'disarmed':<9} {self.landed:<10} "
                f"N {n:7.2f} E {e:7.2f} alt {-d:6.2f} m  {self.speed:4.1f} m/s")


async def wait_disarmed_on_ground(vehicle, s: State, max_wait: float, what: str) -> None:
    async def done():
        await s.read()
        return not s.armed and s.landed == "ON_GROUND"
    await wait_until(done, max_wait, what, lambda: say(s.line()))


async def do_arm(vehicle, s: State, max_wait: float) -> None:
    await s.read()
    if not s.armed:
        say("arming")
        await vehicle.action.arm()

    async def armed():
        await s.read()
        return s.armed
    await wait_until(armed, max_wait, "the vehicle to arm", lambda: say(s.line()))


async def takeoff(vehicle, args, s: State) -> None:
    if args.alt is not None:
        if not (math.isfinite(args.alt) and args.alt > 0):
            from .cli import UsageError
            raise UsageError(f"--alt must be a positive altitude in metres, not {args.alt:g}")
        await vehicle.action.set_takeoff_altitude(args.alt)
    target = await vehicle.action.get_takeoff_altitude()
    await s.read()
    if not s.armed:
        await do_arm(vehicle, s, args.max_wait)
    say(f"taking off to {target:.2f} m")
    await vehicle.action.takeoff()

    async def there():
        await s.read()
        return (s.in_air and abs(s.pos.relative_altitude_m - target) < args.tolerance
                and s.speed < SETTLED_SPEED_M_S and s.mode != "Takeoff")
    await wait_until(there, args.max_wait, f"the takeoff to {target:.2f} m", lambda: say(s.line()))
    say(f"at {s.pos.relative_altitude_m:.2f} m above home, {s.mode}")


async def goto(vehicle, args, s: State) -> None:
    from mavkit.geo import geodetic_to_ned, ned_to_geodetic

    from .cli import UsageError

    by_ned = bool(args.ned)
    by_geo = any(v is not None for v in (args.lat, args.lon, args.alt))
    if by_ned == by_geo or (by_ned and len(args.ned) != 3) or (
            by_geo and any(v is None for v in (args.lat, args.lon, args.alt))):
        raise UsageError("give either NORTH EAST DOWN or all of --lat --lon --alt")
    values = list(args.ned) + [v for v in (args.lat, args.lon, args.alt, args.yaw) if v is not None]
    if not all(math.isfinite(v) for v in values):
        raise UsageError("goto: coordinates and --yaw must be finite numbers")
    h = await vehicle.telemetry.home()
    home = (h.latitude_deg, h.longitude_deg, h.absolute_altitude_m)
    if by_ned:
        target = tuple(args.ned)
        lat, lon, alt = ned_to_geodetic(*target, home)
    else:
        lat, lon, alt = args.lat, args.lon, args.alt
        target = geodetic_to_ned(lat, lon, alt, home)
        if math.hypot(target[0], target[1]) > 10_000:
            raise UsageError(f"goto: {lat:.6f}, {lon:.6f} is {math.hypot(*target[:2]) / 1000:.0f} km "
                             "from home (more than 10 km)")
    await s.read()
    if not s.in_air:
        raise VehicleError("the vehicle is on the ground: take off first (sectorpilot fly takeoff)")
    yaw = args.yaw if args.yaw is not None else float("nan")
    say(f"going to N {target[0]:.2f} E {target[1]:.2f} D {target[2]:.2f} m "
        f"({lat:.7f}, {lon:.7f}, {alt:.2f} m AMSL)" + (f", yaw {yaw:g} deg" if args.yaw is not None else ""))
    await vehicle.action.goto_location(lat, lon, alt, yaw)

    async def there():
        await s.read()
        close = math.dist(s.ned, target) < args.tolerance and s.speed < SETTLED_SPEED_M_S
        return close and (args.yaw is None or yaw_error_deg(s.yaw, args.yaw) < 5.0)
    await wait_until(there, args.max_wait, "arrival at the goto point",
                     lambda: say(s.line() + f"  {math.dist(s.ned, target):6.2f} m to go"))
    say(f"arrived: {math.dist(s.ned, target):.2f} m from the point, {s.mode}")


async def hold(vehicle, args, s: State) -> None:
    say("switching to Hold")
    await vehicle.action.hold()

    async def holding():
        await s.read()
        return s.mode == "Hold"
    await wait_until(holding, args.max_wait, "Hold mode", lambda: say(s.line()))
    say("holding")


async def _come_down(vehicle, s: State, max_wait: float, start, doing: str, what: str,
                     where: str) -> None:
    """Land or return: ask, then wait until the vehicle is on the ground and disarmed."""
    await s.read()
    if s.landed == "ON_GROUND" and not s.armed:
        say("already landed and disarmed")
        return
    say(doing)
    await start()
    await wait_disarmed_on_ground(vehicle, s, max_wait, what)
    say(f"landed at N {s.ned[0]:.2f} E {s.ned[1]:.2f} m{where}, disarmed")


async def land(vehicle, args, s: State) -> None:
    await _come_down(vehicle, s, args.max_wait, vehicle.action.land, "landing",
                     "the landing (landed and disarmed)", "")


async def rtl(vehicle, args, s: State) -> None:
    await _come_down(vehicle, s, args.max_wait, vehicle.action.return_to_launch, "returning to launch",
                     "the return (landed and disarmed)", " from home")


async def arm(vehicle, args, s: State) -> None:
    await do_arm(vehicle, s, args.max_wait)
    say("armed")


async def disarm(vehicle, args, s: State) -> None:
    await s.read()
    if s.armed:
        say("disarming")
        await vehicle.action.disarm()

    async def disarmed():
        await s.read()
        return not s.armed
    await wait_until(disarmed, args.max_wait, "the vehicle to disarm", lambda: say(s.line()))
    say("disarmed")


ACTIONS = {"takeoff": takeoff, "goto": goto, "hold": hold, "land": land, "rtl": rtl,
           "arm": arm, "disarm": disarm}


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError

    if not (args.max_wait > 0 and math.isfinite(args.max_wait)):
        raise UsageError(f"--max-wait must be a positive number of seconds, not {args.max_wait:g}")

    async def flow():
        async with connect(args.connect, args.timeout) as vehicle:
            s = State(vehicle)
            watch = FailsafeWatch(vehicle)
            await watch.start()
            try:
                await first_telemetry(vehicle, args.timeout)
                await ACTIONS[args.action](vehicle, args, s)
            finally:
                watch.stop()
        return 0
    return run_flow(flow(), f"fly {args.action}")


async def first_telemetry(vehicle, timeout_s: float) -> None:
    """Wait for the streams the polled getters read (they return defaults before)."""
    from .vehicle_link import first
    t = vehicle.telemetry
    await first(t.subscribe_position_velocity_ned(), timeout_s, "local position")
    await first(t.subscribe_position(), timeout_s, "position")
    await first(t.subscribe_landed_state(), timeout_s, "landed state")
    await first(t.subscribe_home(), timeout_s, "home position")
