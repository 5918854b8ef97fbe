"""``make demo`` / ``python -m gcs_tools.demo``: the paper's reference flight, flown from the ground.

Starts the SITL (simulator + autopilot) on free ports, so it never clashes with a
``make sitl`` or a ground station already running, then over MAVLink (MAVSDK):
takes off to the flight's first point, streams the flight's setpoints (``paper``:
steps at 10/50/90/130 s, yaw pi sin(0.03125 t), 201 s) through offboard on the
vehicle's clock (simulation time), lands, stops the SITL, prints a Table II
summary from the telemetry log (each loop's last SECTOR_STABILITY_STATUS) and,
when ``sectorpilot report`` is installed, writes the report next to the log.
"""

from __future__ import annotations

import argparse
import asyncio
import importlib.util
import math
import subprocess
import sys
import time
from pathlib import Path

from autopilot.flights import FlightError, load_flight
from verification.schema import LOOP_NAMES, LOOP_TITLES, paper_a


def say(text: str) -> None:
    print(text, flush=True)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m gcs_tools.demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--airframe", default="starmac", help="starmac, hummingbird or a TOML file (default: starmac)")
    p.add_argument("--flight", default="paper", metavar="paper|hifreq|FILE",
                   help="setpoint flight to fly through offboard (default: paper)")
    p.add_argument("--speed", default="10", help="SITL speed, N or max (default: 10)")
    p.add_argument("--out", type=Path, default=Path("demo"), metavar="DIR",
                   help="where the log and the report go (default: ./demo)")
    return p


async def fly(api_url: str, flight) -> dict:
    from types import SimpleNamespace

    from .fly_cmd import State, first_telemetry, land, takeoff
    from .offboard_cmd import fly_setpoints
    from .vehicle_link import connect

    async with connect(api_url, 30.0) as vehicle:
        await first_telemetry(vehicle, 30.0)
        s = State(vehicle)
        n0, e0, d0 = flight.start_ned_m
        await takeoff(vehicle, SimpleNamespace(alt=max(-d0, 0.5), tolerance=0.3, max_wait=120.0), s)
        stats = await fly_setpoints(vehicle, flight.setpoint, flight.duration_s, 1.0, 3.0, 30.0,
                                    f"the {flight.name} flight")
        await land(vehicle, SimpleNamespace(max_wait=180.0), s)
        return stats


def sector_table(tlog: Path, airframe) -> str:
    """Table II from the log: each loop's last SECTOR_STABILITY_STATUS while it ran, with the
    paper's a."""
    from .flightlog import read_log

    loops = read_log(tlog, progress=False).loops

    def num(v) -> str:
        return f"{'-' if v is None or not math.isfinite(v) else format(v, '.4g'):>10}"
    head = f"{'loop':<26}{'k':>10}{'a paper':>10}{'a':>10}{'-1/a':>10}{'margin':>10}  verdict"
    rows = ["Table II (from the telemetry log)", head, "-" * len(head)]
    for key in LOOP_NAMES:
        name = LOOP_TITLES[key]
        paper = paper_a(airframe, key) if airframe is not None else None
        log = loops.get(key)
        if log is None or not log.rows:
            rows.append(f"{name:<26}  not in the log")
            continue
        f = log.final
        rows.append(f"{name:<26}{num(f['k'])}{num(paper)}{num(f['a'])}{num(f['bound'])}"
                    f"{num(f['margin'])}  {f['status'].replace('_', ' ')}")
    return "\n".join(rows)


def main(argv: list[str] | None = None) -> int:
    from airframes import AirframeError, load_airframe

    from .cli import UsageError
    from .launcher import LaunchError, Sitl, SitlOptions, free_udp_port
    from .vehicle_link import VehicleError

    args = build_parser().parse_args(argv)
    try:
        flight = load_flight(args.flight)
        airframe = load_airframe(args.airframe)
    except (FlightError, AirframeError) as exc:
        print(f"demo: error: {exc}", file=sys.stderr)
        return 2
    out = args.out.resolve()
    log_dir = out / "logs"
    log_dir.mkdir(parents=True, exist_ok=True)
    options = SitlOptions(airframe=args.airframe, speed=str(args.speed), log_dir=log_dir,
                          hil_port=0, gcs_port=free_udp_port(), api_port=free_udp_port(),
                          gcs_local_port=0, api_local_port=0)
    sitl = Sitl(options)
    started = time.monotonic()
    say(f"demo: starting the SITL ({args.airframe}, --speed {args.speed}) on free ports")
    try:
        ep = sitl.start()
        say(f"demo: vehicle up: MAVSDK {ep.api_url}, ground station {ep.gcs_url}, log {ep.tlog}")
        say(f"demo: flying '{flight.name}' ({flight.description}) from the ground over MAVLink")
        stats = asyncio.run(fly(ep.api_url, flight))
    except (LaunchError, VehicleError, UsageError) as exc:
        print(f"demo: error: {exc}", file=sys.stderr)
        return 1
    finally:
        sitl.stop()
    say(f"demo: landed; SITL stopped after {time.monotonic() - started:.0f} s wall")
    tlog = ep.tlog
    say(f"demo: log {tlog}")
    say(sector_table(tlog, airframe))
    say(f"tracking (ground view, distance to the raw setpoint): rms {stats['rms_m']:.3f} m, "
        f"max {stats['max_m']:.3f} m")
    if importlib.util.find_spec("gcs_tools.report_cmd") is not None:
        exe = Path(sys.executable).with_name("sectorpilot")
        cmd = [str(exe) if exe.exists() else sys.executable,
               *([] if exe.exists() else ["-m", "gcs_tools"]), "report", str(tlog), "--out", str(out / "report")]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0:
            print(f"demo: error: sectorpilot report failed: {proc.stderr.strip().splitlines()[-1:]}",
                  file=sys.stderr)
            return 1
        say(proc.stdout.strip())
    else:
        say("demo: (sectorpilot report is not installed yet: no report written)")
    say("demo: done")
    return 0


if __name__ == "__main__":
    sys.exit(main())
