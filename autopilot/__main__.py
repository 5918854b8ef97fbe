"""``python -m autopilot``: the sectorpilot vehicle process.

Talks lockstep HIL to the simulator (``python -m sim``) and MAVLink 2 to ground
stations: by default, like PX4 SITL, it sends to UDP 14550 (QGroundControl) and
14540 (MAVSDK and other API clients) from local ports 18570 and 14580, each
plus the instance number.
"""

from __future__ import annotations

import argparse
import signal
import sys
from pathlib import Path

from airframes import AirframeError, load_airframe
from mavkit.geo import PX4_SITL_HOME


def address(text: str) -> tuple[str, int]:
    host, _, port = text.rpartition(":")
    try:
        number = int(port)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected HOST:PORT, got {text!r}") from None
    if not 0 <= number <= 65535:
        raise argparse.ArgumentTypeError(f"port out of range in {text!r}")
    return host or "127.0.0.1", number


def home(text: str) -> tuple[float, float, float]:
    try:
        lat, lon, alt = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected LAT,LON,ALT, got {text!r}") from None
    if not (-90 <= lat <= 90 and -180 <= lon <= 180):
        raise argparse.ArgumentTypeError(f"latitude or longitude out of range in {text!r}")
    return lat, lon, alt


def microseconds(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        value = -1
    if not 0 <= value <= 1_000_000:
        raise argparse.ArgumentTypeError(f"expected microseconds 0..1000000, got {text!r}")
    return value


def assignment(text: str) -> tuple[str, float]:
    name, eq, raw = text.partition("=")
    try:
        if eq:
            return name.strip().upper(), float(raw)
    except ValueError:
        pass
    raise argparse.ArgumentTypeError(f"expected NAME=VALUE with a number, got {text!r}")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m autopilot", description=__doc__.split("\n\n")[0])
    p.add_argument("--airframe", default="starmac", help="starmac, hummingbird or a TOML file")
    p.add_argument("--instance", type=int, default=0, help="added to every default port and to the system id")
    p.add_argument("--hil", type=address, help="simulator HOST:PORT (default 127.0.0.1:4560+instance)")
    p.add_argument("--gcs-port", type=int, help="GCS remote UDP port (default 14550+instance)")
    p.add_argument("--gcs-local-port", type=int, help="GCS link local port (default 18570+instance)")
    p.add_argument("--api-port", type=int, help="API remote UDP port (default 14540+instance)")
    p.add_argument("--api-local-port", type=int, help="API link local port (default 14580+instance)")
    p.add_argument("--link", type=address, action="append", default=[], metavar="HOST:PORT",
                   help="an extra ground station to send to (repeatable)")
    p.add_argument("--sysid", type=int, help="MAVLink system id (default 1+instance)")
    p.add_argument("--compid", type=int, default=1, help="MAVLink component id (default 1)")
    p.add_argument("--home", type=home, default=PX4_SITL_HOME, help="LAT,LON,ALT of the local origin")
    p.add_argument("--autopilot", choices=("px4", "generic"), default="px4",
                   help="identity announced in HEARTBEAT (default px4, what MAVSDK and QGC expect)")
    p.add_argument("--log-dir", type=Path, help="write a .tlog of the ground-station links here")
    p.add_argument("--busy-poll-us", type=microseconds, default=0, metavar="US",
                   help="poll the simulator this long before blocking; for --speed max with the "
                        "simulator on another core (default 0)")
    p.add_argument("--flight", help="fly a scripted flight from the first sample: paper, hifreq or a CSV")
    p.add_argument("--param", type=assignment, action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter's value from the start (repeatable), e.g. SIM_BAT_DRAIN=120: "
                        "the simulator's SIM_* go to the simulator at its first sample")
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .flights import FlightError, load_flight
    from .mavlink.node import AutopilotNode, NodeConfig
    from .params import ParamError, ParamStore
    from .vehicle import Vehicle

    i = args.instance
    try:
        airframe = load_airframe(args.airframe)
        flight = load_flight(args.flight) if args.flight else None
    except (AirframeError, FlightError) as exc:
        print(f"autopilot: error: {exc}", file=sys.stderr)
        return 2
    params = ParamStore(airframe)
    try:
        for name, value in args.param:
            params.set(name, value)
    except ParamError as exc:
        print(f"autopilot: error: --param: {exc}", file=sys.stderr)
        return 2
    sysid = args.sysid if args.sysid is not None else 1 + i
    if not 1 <= sysid <= 255 or not 1 <= args.compid <= 255:
        print("autopilot: error: --sysid and --compid must be in 1..255", file=sys.stderr)
        return 2
    pick = lambda value, default: default if value is None else value  # noqa: E731
    links = [
        ("gcs", ("127.0.0.1", pick(args.gcs_local_port, 18570 + i)), ("127.0.0.1", pick(args.gcs_port, 14550 + i))),
        ("api", ("127.0.0.1", pick(args.api_local_port, 14580 + i)), ("127.0.0.1", pick(args.api_port, 14540 + i))),
    ] + [(f"extra{n}", ("127.0.0.1", 0), remote) for n, remote in enumerate(args.link)]
    config = NodeConfig(hil_address=args.hil or ("127.0.0.1", 4560 + i), links=links, sysid=sysid,
                        compid=args.compid, home=args.home, log_dir=args.log_dir, instance=i,
                        identity=args.autopilot, busy_poll_s=args.busy_poll_us * 1e-6)
    try:
        node = AutopilotNode(Vehicle(params, flight, sysid, args.home), config)
    except OSError as exc:
        print(f"autopilot: error: cannot open links: {exc}", file=sys.stderr)
        return 2

    def stop(signum, frame):
        node.running = False
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)

    print(f"autopilot: {airframe.name}, system {sysid}, simulator at {config.hil_address[0]}:"
          f"{config.hil_address[1]}", flush=True)
    for link in node.links:
        remote = f"{link.remote[0]}:{link.remote[1]}" if link.remote else "-"
        print(f"autopilot: link {link.name} local {link.local[0]}:{link.local[1]} remote {remote}", flush=True)
    if node.tlog_path:
        print(f"autopilot: log {node.tlog_path}", flush=True)
    node.run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
