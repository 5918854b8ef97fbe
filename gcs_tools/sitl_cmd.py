"""``sectorpilot sitl``: the simulator and the autopilot, side by side; ``--count N``: a fleet."""

from __future__ import annotations

import argparse
import math
import signal
import time
from pathlib import Path

from .launcher import DEFAULT_HOME


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sitl", help="start the simulator and the autopilot (software in the loop)",
        description="Start `python -m sim` and `python -m autopilot` in lockstep over MAVLink/UDP, "
                    "print where ground stations connect, and stop both on Ctrl-C or SIGTERM. "
                    "Ports follow PX4 SITL's multi-vehicle set-up: instance I is system 1+I, "
                    "sends to the ground-station port 14550 (shared) from 18570+I and to the API "
                    "port 14540+I from 14580+I, its simulator on 4560+I. --count N starts N "
                    "vehicles (instances I..I+N-1) in one simulator and one autopilot process.")
    p.add_argument("--airframe", default="starmac", metavar="starmac|hummingbird|PATH")
    p.add_argument("--speed", default="1", metavar="N|max", help="times real time (default 1)")
    p.add_argument("--instance", type=int, default=0, metavar="I",
                   help="PX4's instance: system id 1+I (0..9 on the default ports; the first of --count)")
    fleet = p.add_argument_group("fleet")
    fleet.add_argument("--count", type=int, default=1, metavar="N",
                       help="start N vehicles, instances I..I+N-1, homes on a grid (default 1)")
    fleet.add_argument("--spacing", type=float, default=5.0, metavar="M",
                       help="distance between neighbouring homes of the grid, north and east of "
                            "--home (default %(default)g m)")
    fleet.add_argument("--per-process", type=int, default=20, metavar="M",
                       help="vehicles per simulator/autopilot process pair (default %(default)s)")
    fleet.add_argument("--homes", type=Path, metavar="FILE",
                       help="one home per vehicle instead of the grid: CSV rows or a TOML "
                            "[[vehicle]] list of lat, lon, alt (deg, deg, m AMSL)")
    p.add_argument("--home", default=DEFAULT_HOME, metavar="LAT,LON,ALT",
                   help="local NED origin, deg, deg, m AMSL (default %(default)s)")
    p.add_argument("--gcs", action="append", default=[], metavar="HOST:PORT",
                   help="another ground station to send to (repeatable)")
    p.add_argument("--log-dir", type=Path, default=Path("logs"), metavar="DIR",
                   help="where the autopilot writes its .tlog (default ./logs)")
    p.add_argument("--telemetry-clock", choices=("sim", "wall", "auto"), default="auto",
                   help="stream rates in simulation time (sim, as PX4) or also capped in wall time, "
                        "so that clients keep up at --speed max (wall); auto (default): wall while "
                        "the simulation runs faster than 20x real time (docs/sitl.md)")
    g = p.add_argument_group("simulation")
    g.add_argument("--effects", default="none", metavar="all|none|LIST")
    g.add_argument("--seed", type=int, default=0)
    g.add_argument("--flight", metavar="paper|hifreq|FILE",
                   help="fly a scripted flight from a hover at its start point (as `verify` does)")
    g.add_argument("--state-message", choices=("odometry", "hil_state_quaternion"), default="odometry")
    g.add_argument("--state-source", choices=("estimator", "ground-truth"),
                   help="what the autopilot flies: its estimator on the simulated sensors "
                        "(default, as PX4 SITL flies EKF2) or the simulator's ground truth "
                        "(default with --flight)")
    g.add_argument("--sensors", choices=("realistic", "ideal", "measured"), default="realistic",
                   help="the simulator's sensor models (default %(default)s; docs/hil-link.md)")
    g.add_argument("--record", type=Path, metavar="CSV", help="the simulator writes the true trajectory here")
    g.add_argument("--fail", action="append", default=[], metavar="UNIT:INSTANCE:TYPE[@T]",
                   help="the simulator injects this failure at T s of simulation time, e.g. "
                        "motor:1:off@30 (repeatable; docs/hil-link.md, Failures)")
    g.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="a simulator SIM_* parameter, e.g. SIM_BAT_DRAIN=120 (repeatable)")
    g.add_argument("--pin-cpu", default="auto", metavar="auto|none|N|A,B",
                   help="core placement: auto (at --speed max: one core each, polling, on two "
                        "cores; both on one core otherwise), none, both on core N, or the "
                        "simulator on A and the autopilot on B")
    from autopilot.__main__ import add_security_arguments
    add_security_arguments(p, "--gcs")
    ports = p.add_argument_group("ports (override the instance defaults)")
    for name in ("hil-port", "gcs-port", "api-port", "gcs-local-port", "api-local-port"):
        ports.add_argument(f"--{name}", type=int)
    p.set_defaults(run=run)


def _validate(args) -> None:
    from airframes import AirframeError, load_airframe
    from autopilot.flights import FlightError, load_flight
    from mavkit.failures import parse_failure
    from mavkit.sim_params import parse_assignment
    from sim import parse_effects

    from .cli import UsageError
    try:
        load_airframe(args.airframe)
        parse_effects(args.effects)
        if args.flight:
            load_flight(args.flight)
    except (AirframeError, FlightError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    for option, parse, values in (("--fail", parse_failure, args.fail),
                                  ("--param", parse_assignment, args.param)):
        for value in values:
            try:
                parse(value)
            except ValueError as exc:
                raise UsageError(f"{option}: {exc}") from None
    if args.speed != "max":
        try:
            if float(args.speed) <= 0:
                raise ValueError
        except ValueError:
            raise UsageError(f"--speed must be a positive number or max, got {args.speed!r}") from None
    if args.pin_cpu not in ("auto", "none"):
        from .launcher import pinned_cores
        try:
            pinned_cores(args.pin_cpu)
        except ValueError as exc:
            raise UsageError(str(exc)) from None
    if args.count < 1:
        raise UsageError(f"--count must be at least 1, got {args.count}")
    if args.count > 1 and args.signing_key:
        raise UsageError("--signing-key is one vehicle's key (docs/security.md: one key file per "
                         "vehicle): start signed vehicles one `sectorpilot sitl --instance I` each")
    from mavkit.ports import check_fleet
    try:
        check_fleet(args.instance, args.count, hil=args.hil_port, gcs_remote=args.gcs_port,
                    gcs_local=args.gcs_local_port, api_remote=args.api_port, api_local=args.api_local_port)
    except ValueError as exc:
        raise UsageError(f"--instance/--count: {exc}") from None
    if args.per_process < 1:
        raise UsageError(f"--per-process must be at least 1, got {args.per_process}")
    if not (math.isfinite(args.spacing) and args.spacing >= 0.0):
        raise UsageError(f"--spacing must be a distance >= 0 in metres, got {args.spacing:g}")
    _validate_security(args)


def read_homes(path: Path, count: int) -> list[str]:
    """``--homes FILE``: ``count`` homes as ``LAT,LON,ALT`` from a CSV file (one ``lat,lon,alt``
    row per vehicle, an optional header row, ``#`` comments) or a TOML file (``[[vehicle]]``
    tables with ``lat``, ``lon``, ``alt``); UsageError naming the file, line and fault."""
    from .cli import UsageError, read_text

    text = read_text(path)
    rows: list[tuple[str, tuple]] = []
    if path.suffix.lower() == ".toml":
        import tomllib
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise UsageError(f"{path}: not TOML: {exc}") from None
        vehicles = data.get("vehicle")
        if not isinstance(vehicles, list):
            raise UsageError(f"{path}: expected [[vehicle]] tables with lat, lon, alt")
        for n, v in enumerate(vehicles, 1):
            if not isinstance(v, dict) or not {"lat", "lon", "alt"} <= set(v):
                raise UsageError(f"{path}: vehicle {n}: expected lat, lon and alt")
            rows.append((f"vehicle {n}", (v["lat"], v["lon"], v["alt"])))
    else:
        for n, line in enumerate(text.splitlines(), 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            fields = [f.strip() for f in line.split(",")]
            if not rows and fields and fields[0].lower() in ("lat", "latitude", "lat_deg"):
                continue            # a header
            rows.append((f"line {n}", tuple(fields)))
    homes = []
    for where, values in rows:
        try:
            lat, lon, alt = (float(v) for v in values)
        except (TypeError, ValueError):
            raise UsageError(f"{path}: {where}: expected lat,lon,alt (three numbers), "
                             f"got {', '.join(map(str, values))!r}") from None
        if not all(map(math.isfinite, (lat, lon, alt))) or not (-90 < lat < 90 and -180 <= lon <= 180):
            raise UsageError(f"{path}: {where}: latitude must be in (-90, 90), longitude in "
                             f"[-180, 180], all finite; got {lat:g}, {lon:g}, {alt:g}")
        homes.append(f"{lat!r},{lon!r},{alt!r}")
    if len(homes) != count:
        raise UsageError(f"{path}: {len(homes)} homes for --count {count} (one per vehicle)")
    return homes


def _validate_security(args) -> None:
    """The autopilot's own check before anything starts: a usable key file for a policy."""
    from autopilot.mavlink.signing import SigningError, check_policies

    from .cli import UsageError
    try:
        check_policies(args.signing_key, (args.gcs_signing, args.api_signing, args.link_signing))
    except SigningError as exc:
        raise UsageError(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError
    from .launcher import Fleet, LaunchError, Sitl, SitlOptions, grid_homes

    _validate(args)
    try:
        from autopilot.__main__ import home as parse_home
        parse_home(args.home)
    except argparse.ArgumentTypeError as exc:
        raise UsageError(f"--home: {exc}") from None
    homes = None
    if args.homes:
        homes = read_homes(args.homes, args.count)
    elif args.count > 1:
        homes = grid_homes(args.home, args.count, args.spacing)
    options = SitlOptions(
        airframe=args.airframe, speed=args.speed, instance=args.instance, home=args.home, gcs=args.gcs,
        log_dir=args.log_dir, effects=args.effects, seed=args.seed, flight=args.flight,
        state_message=args.state_message, state_source=args.state_source, sensors=args.sensors,
        record=args.record, pin_cpu=args.pin_cpu,
        fail=args.fail, sim_params=args.param,
        hil_port=args.hil_port, gcs_port=args.gcs_port, api_port=args.api_port,
        gcs_local_port=args.gcs_local_port, api_local_port=args.api_local_port, bind=args.bind,
        signing_key=args.signing_key, gcs_signing=args.gcs_signing, api_signing=args.api_signing,
        link_signing=args.link_signing, telemetry_clock=args.telemetry_clock, count=args.count,
        homes=homes, per_process=args.per_process)
    sitl = Fleet(options, echo=True) if args.count > 1 else Sitl(options, echo=True)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append("SIGTERM"))
    try:
        try:
            ep = sitl.start()
        except LaunchError as exc:
            print(f"sectorpilot sitl: error: {exc}", flush=True)
            return 1
        if args.count > 1:
            print(fleet_table(sitl, args), flush=True)
            print("  Ctrl-C stops every vehicle.", flush=True)
        else:
            _single_banner(ep, args)
        while not stopping:
            died = sitl.poll()
            if died:
                print(f"sectorpilot sitl: {died}; stopping", flush=True)
                return 1
            time.sleep(0.2)
        return 0
    except KeyboardInterrupt:
        return 0
    finally:
        sitl.stop()


def fleet_table(sitl, args) -> str:
    """Who is where: one row per vehicle."""
    homes = sitl.options.vehicle_homes()
    ep0 = sitl.fleet[0]
    pairs = len(sitl.pairs)
    lines = [f"sectorpilot sitl: {len(sitl.fleet)} vehicles ({args.airframe}) are up, speed {args.speed}, "
             f"in {pairs} simulator/autopilot process pair{'s' if pairs > 1 else ''}; "
             f"QGroundControl, MAVProxy, pymavlink: UDP {ep0.gcs_remote[1]} (every vehicle)",
             f"  {'inst':>4} {'sysid':>5} {'simulator':>9} {'GCS from':>8} {'API to':>7} {'API from':>8}  "
             f"{'home (lat, lon, alt AMSL)':<32}{'MAVSDK'}"]
    for k, ep in enumerate(sitl.fleet):
        lat, lon, alt = homes[k].split(",")
        lines.append(f"  {args.instance + k:>4} {ep.sysid:>5} {ep.hil_port:>9} {ep.gcs_local[1]:>8} "
                     f"{ep.api_remote[1]:>7} {ep.api_local[1]:>8}  "
                     f"{f'{float(lat):.7f}, {float(lon):.7f}, {float(alt):g}':<32}{ep.api_url}")
        if ep.tlog:
            lines.append(f"{'':>42}log {ep.tlog}")
    return "\n".join(lines)


def _single_banner(ep, args) -> None:
    print(f"sectorpilot sitl: vehicle {ep.sysid} ({args.airframe}) is up, speed {args.speed}", flush=True)
    print(f"  QGroundControl, MAVProxy, pymavlink: UDP {ep.gcs_remote[1]}  "
          f"(e.g. mavproxy.py --master=udpin:127.0.0.1:{ep.gcs_remote[1]})", flush=True)
    print(f"  MAVSDK and other API clients:       {ep.api_url}", flush=True)
    if args.signing_key:
        print(f"  MAVLink 2 signing key:              {args.signing_key} (the hex key for a ground "
              f"station: sectorpilot keys show {args.signing_key})", flush=True)
    if ep.tlog:
        print(f"  telemetry log:                      {ep.tlog}", flush=True)
    print("  Ctrl-C stops both processes.", flush=True)
