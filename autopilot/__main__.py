"""``python -m autopilot``: the sectorpilot vehicle process.

Talks lockstep HIL to the simulator (``python -m sim``) and MAVLink 2 to ground
stations: by default, like PX4 SITL, it sends to UDP 14550 (QGroundControl, the
same port for every instance) from local port 18570 + I and to 14540 + I (MAVSDK
and other API clients) from 14580 + I, I the instance number (``mavkit.ports``).
``--count N`` hosts the autopilots of instances I..I+N-1 in this one process, each
with its own system id, ports and simulator link (``autopilot.mavlink.fleet``).
"""

from __future__ import annotations

import argparse
import gc
import signal
import sys
from pathlib import Path

from airframes import AirframeError, load_airframe
from mavkit.geo import PX4_SITL_HOME

STATE_SOURCE_NAMES = ("estimator", "ground-truth")
"""autopilot.params.definitions.STATE_SOURCES' names, here so that --help loads no table."""
POLICIES = ("require", "accept", "off")
"""autopilot.mavlink.signing.POLICIES, named here so that --help does not load the dialect."""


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
    p.add_argument("--instance", type=int, default=0,
                   help="PX4's instance: system id 1+I, ports as PX4 SITL (the first of --count)")
    p.add_argument("--count", type=int, default=1, metavar="N",
                   help="host the autopilots of instances I..I+N-1 in this process (default 1)")
    p.add_argument("--hil", type=address, action="append", default=[], metavar="HOST:PORT",
                   help="simulator HOST:PORT (default 127.0.0.1:4560+instance); with --count, "
                        "once per vehicle")
    p.add_argument("--gcs-port", type=int, help="GCS remote UDP port, shared (default 14550)")
    p.add_argument("--gcs-local-port", type=int,
                   help="GCS link local port (default 18570+instance; with --count the first, +1 each)")
    p.add_argument("--api-port", type=int,
                   help="API remote UDP port (default 14540+instance; with --count the first, +1 each)")
    p.add_argument("--api-local-port", type=int,
                   help="API link local port (default 14580+instance; with --count the first, +1 each)")
    p.add_argument("--link", type=address, action="append", default=[], metavar="HOST:PORT",
                   help="an extra ground station to send to (repeatable)")
    p.add_argument("--sysid", type=int, help="MAVLink system id (default 1+instance)")
    p.add_argument("--compid", type=int, default=1, help="MAVLink component id (default 1)")
    p.add_argument("--home", type=home, action="append", default=[], metavar="LAT,LON,ALT",
                   help="the local origin (default PX4's); with --count once for all or once per vehicle")
    p.add_argument("--autopilot", choices=("px4", "generic"), default="px4",
                   help="identity announced in HEARTBEAT (default px4, what MAVSDK and QGC expect)")
    p.add_argument("--log-dir", type=Path, help="write a .tlog of the ground-station links here")
    p.add_argument("--telemetry-clock", choices=("sim", "wall", "auto"), default="auto",  # telemetry.TELEMETRY_CLOCKS
                   help="stream rates in simulation time (sim, as PX4), also capped in wall time so "
                        "that clients keep up (wall), or wall while the simulation runs faster than "
                        "20x real time (auto, the default); docs/sitl.md")
    p.add_argument("--busy-poll-us", type=microseconds, default=0, metavar="US",
                   help="poll the simulator this long before blocking; for --speed max with the "
                        "simulator on another core (default 0)")
    p.add_argument("--flight", help="fly a scripted flight from the first sample: paper, hifreq or a CSV")
    p.add_argument("--state-source", choices=STATE_SOURCE_NAMES,
                   help="what the controller flies (parameter EST_SOURCE): the estimator on the "
                        "simulated sensors (default, as PX4 SITL flies EKF2) or the simulator's "
                        "ground truth (default with --flight, for verification)")
    p.add_argument("--param", type=assignment, action="append", default=[], metavar="NAME=VALUE",
                   help="a parameter's value from the start (repeatable), e.g. SIM_BAT_DRAIN=120: "
                        "the simulator's SIM_* go to the simulator at its first sample")
    net = add_security_arguments(p, "--link")
    net.add_argument("--gcs-bind", type=host_address, metavar="ADDR", help="local address of the GCS link")
    net.add_argument("--api-bind", type=host_address, metavar="ADDR", help="local address of the API link")
    return p


def add_security_arguments(p: argparse.ArgumentParser, extra_links: str):
    """--bind, --signing-key and the links' signing policies (shared with `sectorpilot sitl`,
    whose extra links are ``extra_links``); returns the argument group."""
    net = p.add_argument_group("network exposure and signing (docs/security.md)")
    net.add_argument("--bind", type=host_address, metavar="ADDR",
                     help="local address of every ground-station link (default 127.0.0.1: this "
                          "machine only; 0.0.0.0: every interface)")
    net.add_argument("--signing-key", type=Path, metavar="FILE",
                     help="the vehicle's MAVLink 2 signing key (64 hex digits, mode 0600, from "
                          "`sectorpilot keys create`); its timestamps are kept in FILE.timestamps")
    for link, default, what in (("gcs", "require", "the GCS link"), ("api", "accept", "the API link"),
                                ("link", "require", f"the {extra_links} links")):
        net.add_argument(f"--{link}-signing", choices=POLICIES, metavar="require|accept|off",
                         help=f"signing policy of {what} (default {default} with --signing-key, "
                              "off without)")
    return net


def host_address(text: str) -> str:
    import ipaddress
    try:
        return str(ipaddress.IPv4Address(text))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an IPv4 address such as 127.0.0.1 or "
                                         f"0.0.0.0, got {text!r}") from None


def signing_policies(args) -> dict[str, str]:
    """Each link's policy: as given, else require (gcs, extra links) and accept (api, for
    MAVSDK, which cannot sign) with a key file, off without."""
    keyed = args.signing_key is not None
    pick = lambda given, default: given or (default if keyed else "off")  # noqa: E731
    policies = {"gcs": pick(args.gcs_signing, "require"), "api": pick(args.api_signing, "accept")}
    policies.update({f"extra{n}": pick(args.link_signing, "require") for n in range(len(args.link))})
    return policies


class _Usage(Exception):
    """Bad input: one line on stderr, exit status 2."""


def _fleet_ports(args):
    """Each vehicle's ports (mavkit.ports), checked: no two equal, instances in range."""
    from mavkit.ports import check_fleet
    if args.count < 1:
        raise _Usage(f"--count must be at least 1, got {args.count}")
    if args.count > 1 and args.sysid is not None:
        raise _Usage("--sysid names one vehicle: with --count each has 1 + its instance")
    if args.count > 1 and args.signing_key is not None:
        raise _Usage("--signing-key is one vehicle's key (docs/security.md: one key file per "
                     "vehicle): sign a fleet's vehicles one process each")
    for option, values in (("--hil", args.hil), ("--home", args.home)):
        if len(values) > 1 and len(values) != args.count:
            raise _Usage(f"{option} given {len(values)} times for {args.count} vehicles "
                         "(give it once, or once per vehicle)")
    try:
        return check_fleet(args.instance, args.count, hil=None, gcs_remote=args.gcs_port,
                           gcs_local=args.gcs_local_port, api_remote=args.api_port,
                           api_local=args.api_local_port)
    except ValueError as exc:
        raise _Usage(str(exc)) from None


def vehicle_home(args, k: int = 0) -> tuple[float, float, float]:
    """The k-th vehicle's --home: the one given for all, its own, or PX4's default."""
    return args.home[k if len(args.home) > 1 else 0] if args.home else PX4_SITL_HOME


def warm_up_estimator() -> None:
    """Compile (or load from numba's cache) the estimator's kernels before the links open.

    Done in the first lockstep steps instead, it would stall the link for seconds (the
    simulator re-sends). A throwaway estimator aligns at rest and fuses baro, heading and
    GNSS once each, which calls every kernel."""
    from .estimation import Estimator, EstimatorConfig, GpsFix

    est = Estimator(EstimatorConfig(req_gps_h_s=0.1))
    fix = GpsFix((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    for k in range(200):
        est.step(k * 0.01, (0.0, 0.0, 0.0), (0.0, 0.0, -9.80665), (0.2, 0.0, 0.4), 488.0,
                 fix if k % 20 == 0 else None)
    est.status()


def state_source(args, flight) -> str:
    """The state source of every vehicle of the process: --state-source, else ground truth for a
    scripted flight (verification) and the estimator otherwise."""
    return args.state_source or ("ground-truth" if flight else "estimator")


def _build_node(args, airframe, flight, ports, k: int):
    """The k-th vehicle's node (its own params, vehicle, links, simulator link)."""
    from .mavlink.node import AutopilotNode, NodeConfig
    from .mavlink.signing import SigningError, is_loopback
    from .params import ParamError, ParamStore
    from .vehicle import Vehicle

    from mavkit.geomag import declination_deg

    from .params.definitions import STATE_SOURCES
    home_lla = vehicle_home(args, k)
    params = ParamStore(airframe)
    # PX4's EKF2_DECL_TYPE geo lookup: the declination of the World Magnetic Model at home
    params.set("EKF2_MAG_DECL", round(declination_deg(*home_lla), 3))
    params.set("EST_SOURCE", STATE_SOURCES[state_source(args, flight)])
    try:
        for name, value in args.param:
            params.set(name, value)
    except ParamError as exc:
        raise _Usage(f"--param: {exc}") from None
    i = ports.instance
    sysid = args.sysid if args.sysid is not None else ports.sysid
    if not 1 <= sysid <= 255 or not 1 <= args.compid <= 255:
        raise _Usage("--sysid and --compid must be in 1..255")
    bind = args.bind or "127.0.0.1"
    gcs_bind, api_bind = args.gcs_bind or bind, args.api_bind or bind
    links = [
        ("gcs", (gcs_bind, ports.gcs_local), ("127.0.0.1", ports.gcs_remote)),
        ("api", (api_bind, ports.api_local), ("127.0.0.1", ports.api_remote)),
    ] + [(f"extra{n}", (bind, 0), remote) for n, remote in enumerate(args.link)]
    for name, (bind, _), (host, port) in links:
        if is_loopback(bind) and not is_loopback(host):
            raise _Usage(f"link {name} sends to {host}:{port}, another machine, but is bound to "
                         f"{bind}: give --bind 0.0.0.0 (or this machine's address on that network)")
    hil = args.hil[k if len(args.hil) > 1 else 0] if args.hil else ("127.0.0.1", ports.hil)
    config = NodeConfig(hil_address=hil, links=links, sysid=sysid,
                        compid=args.compid, home=home_lla, log_dir=args.log_dir, instance=i,
                        identity=args.autopilot, busy_poll_s=args.busy_poll_us * 1e-6,
                        signing_key=args.signing_key, signing=signing_policies(args),
                        telemetry_clock=args.telemetry_clock)
    try:
        return AutopilotNode(Vehicle(params, flight, sysid, home_lla), config)
    except SigningError as exc:
        raise _Usage(str(exc)) from None
    except OSError as exc:
        raise _Usage(f"cannot open links: {exc}") from None


def _announce(node, airframe) -> None:
    """The node's lines for the launcher and for people (one vehicle's block)."""
    from .mavlink.signing import fingerprint

    config = node.config
    print(f"autopilot: {airframe.name}, system {config.sysid}, simulator at {config.hil_address[0]}:"
          f"{config.hil_address[1]}", flush=True)
    if node.signing.key_path is not None:
        key = node.signing.key
        print(f"autopilot: signing key {node.signing.key_path} " + (
            f"(fingerprint {fingerprint(key)})" if key is not None else
            "does not exist yet: SETUP_SIGNING on a loopback link installs it"), flush=True)
    for link in node.links:
        remote = f"{link.remote[0]}:{link.remote[1]}" if link.remote else "-"
        print(f"autopilot: link {link.name} local {link.local[0]}:{link.local[1]} remote {remote} "
              f"{link.signing.describe()}", flush=True)
        if not link.signing.loopback and link.signing.policy != "require":
            option = f"--{'link' if link.name.startswith('extra') else link.name}-signing require"
            print(f"autopilot: WARNING: link {link.name} is reachable from other machines "
                  f"({link.local[0]}:{link.local[1]}) and does not require signing: anyone who can "
                  f"send it a UDP datagram can command the vehicle (give it {option}"
                  f"{'' if node.signing.key_path else ' with --signing-key FILE'}, or bind it to "
                  "127.0.0.1)", flush=True)
    if node.tlog_path:
        print(f"autopilot: log {node.tlog_path}", flush=True)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    from .flights import FlightError, load_flight

    try:
        airframe = load_airframe(args.airframe)
        flight = load_flight(args.flight) if args.flight else None
    except (AirframeError, FlightError) as exc:
        print(f"autopilot: error: {exc}", file=sys.stderr)
        return 2
    nodes = []
    try:
        fleet_ports = _fleet_ports(args)
        if state_source(args, flight) == "estimator":
            warm_up_estimator()         # once for the process, before any link opens
        for k, ports in enumerate(fleet_ports):
            nodes.append(_build_node(args, airframe, flight, ports, k))
    except _Usage as exc:
        for node in nodes:
            node.close()
        print(f"autopilot: error: {exc}", file=sys.stderr)
        return 2

    if len(nodes) == 1:
        runner = nodes[0]
    else:
        from .mavlink.fleet import NodeFleet
        runner = NodeFleet(nodes)

    def stop(signum, frame):
        runner.running = False
    signal.signal(signal.SIGTERM, stop)
    signal.signal(signal.SIGINT, stop)
    for node in nodes:
        _announce(node, airframe)
    # everything built so far lives as long as the process: out of the collector's sight, a
    # full collection no longer walks it (~100 ms with the dialect loaded: a stalled step)
    gc.freeze()
    runner.run()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
