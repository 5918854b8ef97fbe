"""``sectorpilot sitl``: the simulator and the autopilot, side by side."""

from __future__ import annotations

import argparse
import signal
import time
from pathlib import Path

from .launcher import DEFAULT_HOME


def add_parser(sub) -> None:
    p = sub.add_parser(
        "sitl", help="start the simulator and the autopilot (software in the loop)",
        description="Start `python -m sim` and `python -m autopilot` in lockstep over MAVLink/UDP, "
                    "print where ground stations connect, and stop both on Ctrl-C or SIGTERM. "
                    "Ports follow PX4 SITL; --instance I adds I to each, so several vehicles run "
                    "side by side.")
    p.add_argument("--airframe", default="starmac", metavar="starmac|hummingbird|PATH")
    p.add_argument("--speed", default="1", metavar="N|max", help="times real time (default 1)")
    p.add_argument("--instance", type=int, default=0, metavar="I")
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
    if not 0 <= args.instance <= 100:
        raise UsageError("--instance must be in 0..100")
    _validate_security(args)


def _validate_security(args) -> None:
    """The autopilot's own check before anything starts: a usable key file for a policy."""
    from autopilot.mavlink.signing import SigningError, check_policies

    from .cli import UsageError
    try:
        check_policies(args.signing_key, (args.gcs_signing, args.api_signing, args.link_signing))
    except SigningError as exc:
        raise UsageError(str(exc)) from None


def run(args: argparse.Namespace) -> int:
    from .launcher import LaunchError, Sitl, SitlOptions

    _validate(args)
    options = SitlOptions(
        airframe=args.airframe, speed=args.speed, instance=args.instance, home=args.home, gcs=args.gcs,
        log_dir=args.log_dir, effects=args.effects, seed=args.seed, flight=args.flight,
        state_message=args.state_message, state_source=args.state_source, sensors=args.sensors,
        record=args.record, pin_cpu=args.pin_cpu,
        fail=args.fail, sim_params=args.param,
        hil_port=args.hil_port, gcs_port=args.gcs_port, api_port=args.api_port,
        gcs_local_port=args.gcs_local_port, api_local_port=args.api_local_port, bind=args.bind,
        signing_key=args.signing_key, gcs_signing=args.gcs_signing, api_signing=args.api_signing,
        link_signing=args.link_signing, telemetry_clock=args.telemetry_clock)
    sitl = Sitl(options, echo=True)
    stopping = []
    signal.signal(signal.SIGTERM, lambda *_: stopping.append("SIGTERM"))
    try:
        try:
            ep = sitl.start()
        except LaunchError as exc:
            print(f"sectorpilot sitl: error: {exc}", flush=True)
            return 1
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
