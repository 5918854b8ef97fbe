"""``sectorpilot monitor``: a live terminal view of the vehicle and its sector-stability monitor.

Uses ``rich`` (``rich.live.Live`` on the terminal's alternate screen): the view is
redrawn in place a few times a second and, on Ctrl-C, the alternate screen is
left and the cursor restored, so the terminal is as it was (exit status 0).
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import time
from collections import deque
from dataclasses import dataclass, field

from verification.schema import LOOP_NAMES, LOOP_TITLES

from .modes import mode_name

DEFAULT_URL = "udpin:127.0.0.1:14550"
SPARK = "▁▂▃▄▅▆▇█"
SPARK_MARGIN = 102
"""Terminal columns taken by the panel and the loop table's other columns."""
STATUS = {0: ("no excitation", "yellow"), 1: ("satisfied", "green"), 2: ("VIOLATED", "bold white on red"),
          3: ("idle", "dim")}
MAV_TYPE_GCS = 6


def add_parser(sub) -> None:
    p = sub.add_parser(
        "monitor", help="live terminal view: mode, position, setpoint and each loop's sector status",
        description="Listen to a vehicle's MAVLink stream (pymavlink, sectorpilot dialect) and show its "
                    "mode, arming, position and conditioned setpoint, and for each of the four loops "
                    "the sector coefficient a, the bound -1/a, the margin -k a, the Corollary 1 verdict "
                    "and a sparkline of recent a values, refreshed in place. Ctrl-C quits.")
    p.add_argument("--connect", default=DEFAULT_URL, metavar="URL",
                   help=f"pymavlink connection string (default: {DEFAULT_URL}, the GCS port)")
    p.add_argument("--timeout", type=float, metavar="S",
                   help="give up (exit 2) if no vehicle heartbeat arrives within S seconds (default: wait)")
    p.add_argument("--history", type=int, default=40, metavar="N",
                   help="number of a values in each loop's sparkline (default: 40)")
    p.add_argument("--refresh", type=float, default=4.0, metavar="HZ", help="redraws per second (default: 4)")
    p.set_defaults(run=run)


def sparkline(values, width: int | None = None) -> str:
    """Unicode bars scaled between the finite minimum and maximum; NaN as a blank."""
    vals = list(values)[-width:] if width else list(values)
    finite = [v for v in vals if v is not None and math.isfinite(v)]
    if not finite:
        return " " * len(vals)
    lo, hi = min(finite), max(finite)
    span = hi - lo
    out = []
    for v in vals:
        if v is None or not math.isfinite(v):
            out.append(" ")
        else:
            out.append(SPARK[int(round((v - lo) / span * (len(SPARK) - 1))) if span > 0 else len(SPARK) // 2])
    return "".join(out)


@dataclass
class LoopState:
    msg: object = None
    history: deque = field(default_factory=lambda: deque(maxlen=40))


@dataclass
class State:
    url: str
    history: int
    sysid: int | None = None
    heartbeat: object = None
    mode: str = "-"
    armed: bool = False
    position: object = None
    target: object = None
    attitude: object = None
    statustext: str = ""
    messages: int = 0
    last_rx: float = 0.0
    loops: dict = field(default_factory=dict)

    def __post_init__(self):
        self.loops = {i: LoopState(history=deque(maxlen=self.history)) for i in range(len(LOOP_NAMES))}

    def handle(self, m) -> None:
        kind = m.get_type()
        if kind == "BAD_DATA":
            return
        if self.sysid is not None and m.get_srcSystem() != self.sysid:
            return
        self.messages += 1
        self.last_rx = time.monotonic()
        if kind == "HEARTBEAT":
            if m.type == MAV_TYPE_GCS or m.get_srcComponent() != 1:
                return
            from pymavlink import mavutil
            self.heartbeat = m
            self.armed = bool(m.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)
            self.mode = mode_name(m.custom_mode)
        elif kind == "LOCAL_POSITION_NED":
            self.position = m
        elif kind == "POSITION_TARGET_LOCAL_NED":
            self.target = m
        elif kind == "ATTITUDE":
            self.attitude = m
        elif kind == "STATUSTEXT":       # long texts come in chunks of 50 characters
            text = m.text
            self.statustext = self.statustext + text if getattr(m, "chunk_seq", 0) else text
        elif kind == "SECTOR_STABILITY_STATUS" and m.loop in self.loops:
            loop = self.loops[m.loop]
            loop.msg = m
            loop.history.append(m.a)


def _f(v, fmt=".4g") -> str:
    return "-" if v is None or not math.isfinite(v) else format(v, fmt)


def render(state: State, width: int = 140):
    from rich.console import Group
    from rich.panel import Panel
    from rich.table import Table
    from rich.text import Text

    age = time.monotonic() - state.last_rx if state.last_rx else float("inf")
    link = Text("link ok", style="green") if age < 2.0 else Text(f"no data for {age:.0f} s", style="bold red")
    head = Text.assemble(("mode ", "dim"), (state.mode, "bold"), "   ",
                         ("ARMED", "bold red") if state.armed else ("disarmed", "green"), "   ",
                         (f"system {state.sysid}", "dim"), "   ", link,
                         ("   " + f"{state.messages} messages", "dim"))
    pos = Table.grid(padding=(0, 2))
    pos.add_column(style="dim")
    for _ in range(4):
        pos.add_column(justify="right")
    pos.add_row("", "north (m)", "east (m)", "down (m)", "yaw (deg)")
    p, t, a = state.position, state.target, state.attitude
    pos.add_row("position", *(_f(v, ".3f") for v in ((p.x, p.y, p.z) if p else (None,) * 3)),
                _f(math.degrees(a.yaw), ".1f") if a else "-")
    pos.add_row("setpoint zeta_d", *(_f(v, ".3f") for v in ((t.x, t.y, t.z) if t else (None,) * 3)),
                _f(math.degrees(t.yaw), ".1f") if t else "-")
    if p and t:
        err = math.sqrt((t.x - p.x) ** 2 + (t.y - p.y) ** 2 + (t.z - p.z) ** 2)
        pos.add_row("|zeta_d - zeta|", _f(err, ".3f"), "", "", "")

    loops = Table(title="sector stability (Corollary 1: margin -k a < 1)", expand=False)
    spark = max(8, min(state.history, width - SPARK_MARGIN))      # what fits next to the numbers
    for col, just in (("loop", "left"), ("k", "right"), ("a", "right"), ("bound -1/a", "right"),
                      ("margin", "right"), ("a windowed", "right"), ("status", "left"),
                      (f"a, last {spark}", "left")):
        loops.add_column(col, justify=just, no_wrap=True, overflow="crop")
    for i, name in enumerate(LOOP_NAMES):
        ls = state.loops[i]
        m = ls.msg
        if m is None:
            loops.add_row(LOOP_TITLES[name], "-", "-", "-", "-", "-", Text("waiting", style="dim"), "")
            continue
        label, style = STATUS.get(m.status, (str(m.status), ""))
        row_style = "on dark_red" if m.status == 2 else None
        loops.add_row(LOOP_TITLES[name], _f(m.k), _f(m.a), _f(m.bound), _f(m.margin, ".3f"),
                      _f(m.a_windowed), Text(label, style=style),
                      Text(sparkline(ls.history, spark).ljust(spark), style="cyan"), style=row_style)
    last = Text.assemble(("last message: ", "dim"), state.statustext or "-")
    footer = Text(f"{state.url}   Ctrl-C to quit", style="dim")
    return Panel(Group(head, Text(""), pos, Text(""), loops, last, footer), title="sectorpilot monitor")


def _wait_for_heartbeat(conn, state: State, timeout_s: float | None) -> None:
    """Until a vehicle's HEARTBEAT arrives; a waiting line on stderr (a terminal only)."""
    from .cli import UsageError
    t0 = time.monotonic()
    tty = sys.stderr.isatty()
    if tty:
        sys.stderr.write(f"waiting for heartbeat on {state.url} ...")
        sys.stderr.flush()
    try:
        while True:
            remaining = None if timeout_s is None else timeout_s - (time.monotonic() - t0)
            if remaining is not None and remaining <= 0:
                raise UsageError(f"no heartbeat from a vehicle on {state.url} within {timeout_s:g} s")
            m = conn.recv_match(type="HEARTBEAT", blocking=True,
                                timeout=0.5 if remaining is None else min(0.5, remaining))
            if m is not None and m.type != MAV_TYPE_GCS and m.get_srcComponent() == 1:
                state.sysid = m.get_srcSystem()
                state.handle(m)
                return
    finally:
        if tty:
            sys.stderr.write("\r\x1b[K")
            sys.stderr.flush()


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError
    try:
        from rich.console import Console
        from rich.live import Live
    except ImportError:
        raise UsageError("the 'rich' package is needed: pip install rich") from None
    from pymavlink import mavutil

    from autopilot.mavlink.dialect import use_dialect

    if args.history < 1 or args.refresh <= 0 or (args.timeout is not None and args.timeout <= 0):
        raise UsageError("--history, --refresh and --timeout must be positive")
    use_dialect()
    try:
        conn = mavutil.mavlink_connection(args.connect, dialect="sectorpilot", source_system=255)
    except Exception as exc:                            # noqa: BLE001 - pymavlink raises anything
        raise UsageError(f"cannot open {args.connect}: {exc}") from None
    state = State(url=args.connect, history=args.history)
    # SIGTERM (and a closed terminal) leave the screen as cleanly as Ctrl-C
    for sig in (signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, _interrupt)
    try:
        _wait_for_heartbeat(conn, state, args.timeout)
        console = Console()
        period = 1.0 / args.refresh
        with Live(render(state, console.width), console=console, screen=True, auto_refresh=False,
                  redirect_stdout=False, redirect_stderr=False) as live:
            next_draw = time.monotonic()
            while True:
                m = conn.recv_match(blocking=True, timeout=min(period, 0.1))
                while m is not None:
                    state.handle(m)
                    if time.monotonic() >= next_draw:
                        break
                    m = conn.recv_match(blocking=False)
                if time.monotonic() >= next_draw:
                    live.update(render(state, console.width), refresh=True)
                    next_draw = time.monotonic() + period
    except KeyboardInterrupt:
        pass
    finally:
        conn.close()
    print(f"sectorpilot monitor: stopped ({state.messages} messages from system {state.sysid})", file=sys.stderr)
    return 0
