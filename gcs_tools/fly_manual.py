"""``sectorpilot fly manual``: fly with sticks, for people without QGroundControl.

Sticks go out through MAVSDK's ManualControl plugin (``set_manual_control_input(x, y,
z, r)``: x forward, y right, r yaw right in -1..1, z throttle 0..1 with 0.5 centred, sent
as MANUAL_CONTROL int16 times 1000), ``--rate`` times a second, from one of:

* ``--script FILE.csv``: rows ``t,x,y,z,r``; each row's sticks hold from its t to the next
  row, the last row's t ends the sequence. The file runs on the vehicle's clock (its
  ATTITUDE time since boot: simulation time in SITL) unless ``--clock wall``.
* ``--keyboard``: a terminal UI (the standard library's curses: it reads single key
  presses, which rich, for all its drawing, does not). A terminal reports presses, not
  releases, so the keys move latched sticks in steps: w/s pitch, a/d roll, left/right
  yaw, up/down throttle, space centres pitch, roll and yaw, c centres everything, q ends.

The vehicle is switched to ``--mode`` (Position, Altitude: ManualControl's
``start_position_control``/``start_altitude_control``; Stabilized: DO_SET_MODE 1 7 0) once
the sticks stream, armed if needed (PX4's throttle checks apply: low throttle in
Stabilized, not above centre otherwise). At the end ``--then land`` (default) lands and
streams centred sticks until the disarm; ``hold`` switches to Hold and stops, ``none``
just stops. Sticks that stop while the vehicle is armed are a lost RC for it: after
COM_RC_LOSS_T and COM_FAIL_ACT_T's Hold its failsafe (NAV_RCL_ACT, PX4's default Return)
acts in every mode that COM_RCL_EXCEPT does not except, Hold included unless bit 1 is set,
as in PX4; with ``hold`` the tool says so when that bit is clear.
"""

from __future__ import annotations

import argparse
import asyncio
import bisect
import contextlib
import io
import math
import sys
from pathlib import Path

from .modes import mavsdk_mode_name
from .vehicle_link import VehicleError, connect, file_clock, first, run_flow, say, wait_until

MODES = {"position": "Position", "altitude": "Altitude", "stabilized": "Stabilized"}
CENTRED = (0.0, 0.0, 0.5, 0.0)
PX4_MAIN_STABILIZED = 7


def add_arguments(a: argparse.ArgumentParser) -> None:
    source = a.add_mutually_exclusive_group(required=True)
    source.add_argument("--script", type=Path, metavar="FILE.csv",
                        help="stick sequence: a header t,x,y,z,r; x, y, r in -1..1, z in 0..1 (0.5 centred)")
    source.add_argument("--keyboard", action="store_true", help="fly from the keyboard (a terminal UI)")
    a.add_argument("--mode", choices=tuple(MODES), default="position",
                   help="the manual mode to fly (default: position)")
    a.add_argument("--rate", type=float, default=50.0, metavar="HZ",
                   help="sticks sent per second of wall time (default: 50; at a SITL --speed N the "
                        "vehicle sees N times fewer per simulated second, against COM_RC_LOSS_T)")
    a.add_argument("--then", choices=("land", "hold", "none"), default="land",
                   help="at the end: land and wait for the disarm (default), switch to Hold, or just "
                        "stop (without sticks an armed vehicle's RC-loss failsafe acts, see COM_RCL_EXCEPT)")
    a.add_argument("--clock", choices=("vehicle", "wall"), default="vehicle",
                   help="time base of --script: the vehicle's time since boot (simulation time in "
                        "SITL) or this computer's clock (default: vehicle)")
    a.add_argument("--step", type=float, default=0.25, metavar="F",
                   help="--keyboard: how far one key press moves a stick (default: 0.25; throttle: a fifth)")


def parse_stick_csv(text: str, source: str) -> tuple[list[float], list[tuple[float, ...]]]:
    """``t,x,y,z,r`` rows (autopilot.flights.parse_timed_csv) with the sticks' ranges checked."""
    from autopilot.flights import FlightError, parse_timed_csv

    from .cli import UsageError

    try:
        times, rows = parse_timed_csv(text, ("x", "y", "z", "r"), source)
    except FlightError as exc:
        raise UsageError(str(exc)) from None
    for line, (x, y, z, r) in enumerate(rows, start=2):
        for name, value, low in (("x", x, -1.0), ("y", y, -1.0), ("z", z, 0.0), ("r", r, -1.0)):
            if not low <= value <= 1.0:
                raise UsageError(f"{source}: line {line}: {name} = {value:g} is outside "
                                 f"[{low:g}, 1] (z: 0..1, 0.5 centred; x, y, r: -1..1)")
    return times, rows


class StickStream:
    """``value`` (x, y, z, r) sent with set_manual_control_input every 1/rate s, from a task."""

    def __init__(self, system, rate_hz: float, value=CENTRED):
        from mavsdk.asyncio.plugins.manual_control import ManualControlAsync

        self.manual_control = ManualControlAsync(system)
        self.value, self.period_s, self._running = tuple(value), 1.0 / rate_hz, True
        self._task = None

    async def start(self) -> None:
        await self.manual_control.set_manual_control_input(*self.value)
        self._task = asyncio.ensure_future(self._send())

    async def _send(self) -> None:
        while self._running:
            await self.manual_control.set_manual_control_input(*self.value)
            await asyncio.sleep(self.period_s)

    async def stop(self) -> None:
        self._running = False
        if self._task is not None:
            await self._task


class StatusTexts:
    """The vehicle's STATUSTEXTs, kept to say why it refused something."""

    def __init__(self, telemetry):
        self.texts: list[str] = []
        self._task = asyncio.ensure_future(self._collect(telemetry))

    async def _collect(self, telemetry) -> None:
        async for status in telemetry.subscribe_status_text():
            self.texts.append(status.text)

    def reason(self, since: int, fallback) -> str:
        return self.texts[-1] if len(self.texts) > since else str(fallback)

    def close(self) -> None:
        self._task.cancel()


async def refused_with_reason(texts: StatusTexts, what: str, call) -> None:
    """``await call()``; a refusal (MAVSDK error) becomes a VehicleError with the vehicle's reason."""
    from mavsdk.exceptions import MavsdkError

    seen = len(texts.texts)
    try:
        await call()
    except MavsdkError as exc:
        await asyncio.sleep(0.3)                # the STATUSTEXT follows the COMMAND_ACK
        raise VehicleError(f"the vehicle refused {what}: {texts.reason(seen, exc)}") from None


async def enter_mode(vehicle, stream: StickStream, texts: StatusTexts, mode: str, timeout_s: float) -> None:
    name = MODES[mode]
    say(f"switching to {name}")
    if mode == "position":
        call = stream.manual_control.start_position_control
    elif mode == "altitude":
        call = stream.manual_control.start_altitude_control
    else:
        call = _stabilized_setter(vehicle)
    await refused_with_reason(texts, name, call)

    async def in_mode():
        return mavsdk_mode_name(await vehicle.telemetry.flight_mode()) == name
    await wait_until(in_mode, timeout_s, f"{name} mode")


def _stabilized_setter(vehicle):
    """DO_SET_MODE 1 7 0 through MavlinkDirect (ManualControl has no Stabilized starter)."""
    async def set_stabilized():
        import json

        from mavsdk.asyncio.plugins.mavlink_direct import MavlinkDirectAsync
        from mavsdk.exceptions import MavsdkError
        from mavsdk.plugins.mavlink_direct import MavlinkMessage

        fields = {"target_system": vehicle.system_id, "target_component": 1, "command": 176,
                  "confirmation": 0, "param1": 1, "param2": PX4_MAIN_STABILIZED, "param3": 0,
                  "param4": 0, "param5": 0, "param6": 0, "param7": 0}
        ack = await MavlinkDirectAsync(vehicle.system).send_command(MavlinkMessage(
            "COMMAND_LONG", 0, 0, vehicle.system_id, 1, json.dumps(fields)))
        result = json.loads(ack.fields_json or "{}").get("result")
        if result != 0:
            raise MavsdkError(f"COMMAND_ACK result {result}")
    return set_stabilized


async def arm_if_needed(vehicle, texts: StatusTexts, timeout_s: float) -> None:
    if await vehicle.telemetry.armed():
        return
    say("arming")
    await refused_with_reason(texts, "arming", vehicle.action.arm)

    async def armed():
        return await vehicle.telemetry.armed()
    await wait_until(armed, timeout_s, "the vehicle to arm")


async def finish(vehicle, stream: StickStream, then: str, max_wait_s: float) -> None:
    stream.value = CENTRED
    if then == "hold":
        say("switching to Hold")
        await vehicle.action.hold()

        async def holding():
            return mavsdk_mode_name(await vehicle.telemetry.flight_mode()) == "Hold"
        await wait_until(holding, max_wait_s, "Hold mode")
        await warn_rc_loss_in_hold(vehicle)
    elif then == "land":
        from .fly_cmd import State, wait_disarmed_on_ground
        say("landing")
        await vehicle.action.land()
        await wait_disarmed_on_ground(vehicle, State(vehicle), max_wait_s, "the landing")
    await stream.stop()


async def warn_rc_loss_in_hold(vehicle) -> None:
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.exceptions import MavsdkError

    try:
        excepted = await ParamAsync(vehicle.system).get_param_int("COM_RCL_EXCEPT")
    except MavsdkError:
        return
    if not excepted & 2 and await vehicle.telemetry.armed():
        say("note: the sticks stop now; COM_RCL_EXCEPT does not except Hold (bit 1), so the "
            "vehicle's RC-loss failsafe (NAV_RCL_ACT) acts after COM_RC_LOSS_T and COM_FAIL_ACT_T")


async def fly_script(vehicle, stream: StickStream, times, rows, clock: str, timeout_s: float) -> None:
    now_s = await file_clock(vehicle.telemetry, timeout_s, clock)
    last_print = -math.inf
    while (t := await now_s()) < times[-1]:
        stream.value = rows[max(bisect.bisect_right(times, t) - 1, 0)]
        if t - last_print >= 1.0:
            last_print = t
            pv = (await vehicle.telemetry.position_velocity_ned()).position
            mode = mavsdk_mode_name(await vehicle.telemetry.flight_mode())
            x, y, z, r = stream.value
            say(f"  t {t:6.1f}/{times[-1]:g} s  sticks x {x:+.2f} y {y:+.2f} z {z:.2f} r {r:+.2f}  "
                f"N {pv.north_m:6.2f} E {pv.east_m:6.2f} alt {-pv.down_m:6.2f} m  {mode}")
        await asyncio.sleep(min(stream.period_s, 0.05))
    stream.value = rows[-1]


class Keyboard:
    """Key presses -> latched sticks (a terminal reports no key releases)."""

    AXES = {"w": (0, 1), "s": (0, -1), "d": (1, 1), "a": (1, -1), "right": (3, 1), "left": (3, -1),
            "up": (2, 1), "down": (2, -1)}

    def __init__(self, step: float):
        self.step = step
        self.sticks = list(CENTRED)
        self.quit = False

    def press(self, key: str) -> None:
        if key == "q":
            self.quit = True
        elif key == " ":
            self.sticks[0] = self.sticks[1] = self.sticks[3] = 0.0
        elif key == "c":
            self.sticks = list(CENTRED)
        elif key in self.AXES:
            axis, sign = self.AXES[key]
            low, step = (0.0, self.step / 5.0) if axis == 2 else (-1.0, self.step)
            self.sticks[axis] = round(min(1.0, max(low, self.sticks[axis] + sign * step)), 6)

    @property
    def value(self) -> tuple[float, ...]:
        return tuple(self.sticks)


HELP = ("w/s pitch  a/d roll  left/right yaw  up/down throttle  "
        "space: centre pitch, roll, yaw  c: centre all  q: quit")


async def fly_keyboard(vehicle, stream: StickStream, screen, step: float) -> None:
    import curses

    keys = {curses.KEY_UP: "up", curses.KEY_DOWN: "down", curses.KEY_LEFT: "left",
            curses.KEY_RIGHT: "right"}
    screen.nodelay(True)
    keyboard = Keyboard(step)
    t = vehicle.telemetry
    while not keyboard.quit:
        while (code := screen.getch()) != -1:
            keyboard.press(keys.get(code, chr(code).lower() if 0 <= code < 256 else ""))
        stream.value = keyboard.value
        pv = (await t.position_velocity_ned()).position
        mode = mavsdk_mode_name(await t.flight_mode())
        x, y, z, r = keyboard.value
        lines = ["sectorpilot fly manual (keyboard)", "",
                 f"mode {mode:<12} {'armed' if await t.armed() else 'disarmed':<9}"
                 f"N {pv.north_m:7.2f}  E {pv.east_m:7.2f}  alt {-pv.down_m:6.2f} m",
                 f"sticks  pitch (x) {x:+.2f}  roll (y) {y:+.2f}  throttle (z) {z:.2f}  yaw (r) {r:+.2f}",
                 "", HELP]
        screen.erase()
        for row, line in enumerate(lines):
            screen.addstr(row, 0, line[:max(curses.COLS - 1, 1)])
        screen.refresh()
        await asyncio.sleep(0.05)


def run_manual(args: argparse.Namespace) -> int:
    from .cli import UsageError, read_text

    if not (args.max_wait > 0 and math.isfinite(args.max_wait)):
        raise UsageError(f"--max-wait must be a positive number of seconds, not {args.max_wait:g}")
    if not (math.isfinite(args.rate) and 1.0 <= args.rate <= 500.0):
        raise UsageError(f"--rate must be between 1 and 500 Hz, not {args.rate:g}")
    if not (math.isfinite(args.step) and 0.0 < args.step <= 1.0):
        raise UsageError(f"--step must be in (0, 1], not {args.step:g}")
    times = rows = None
    if args.script is not None:
        times, rows = parse_stick_csv(read_text(args.script), str(args.script))
    elif not (sys.stdin.isatty() and sys.stdout.isatty()):
        raise UsageError("--keyboard needs a terminal (use --script FILE.csv otherwise)")

    async def flow(screen=None):
        async with connect(args.connect, args.timeout) as vehicle:
            await first(vehicle.telemetry.subscribe_flight_mode(), args.timeout, "flight mode")
            await first(vehicle.telemetry.subscribe_position_velocity_ned(), args.timeout, "local position")
            texts = StatusTexts(vehicle.telemetry)
            stream = StickStream(vehicle.system, args.rate, rows[0] if rows else CENTRED)
            await stream.start()
            try:
                await asyncio.sleep(0.2)                    # the vehicle has sticks before the switch
                await enter_mode(vehicle, stream, texts, args.mode, args.max_wait)
                await arm_if_needed(vehicle, texts, args.max_wait)
                if screen is None:
                    say(f"{args.script}: {len(times)} rows over {times[-1]:g} s")
                    await fly_script(vehicle, stream, times, rows, args.clock, args.timeout)
                else:
                    await fly_keyboard(vehicle, stream, screen, args.step)
                await finish(vehicle, stream, args.then, args.max_wait)
            finally:
                await stream.stop()
                texts.close()
        say("done")
        return 0

    if args.keyboard:
        import curses
        captured = io.StringIO()                # progress and errors: after the screen is gone
        try:
            with contextlib.redirect_stderr(captured):
                return curses.wrapper(lambda screen: run_flow(flow(screen), "fly manual"))
        finally:
            sys.stderr.write(captured.getvalue())
    return run_flow(flow(), "fly manual")

