"""``sectorpilot verify``: the in-process verification flight (Table II)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "verify", help="fly autopilot.core against sim in one process and reproduce Table II",
        description="Couple the controller and the simulator in one process (lockstep by "
                    "construction), fly a setpoint flight as fast as possible, and print the "
                    "paper's Table II side by side with the measured sector coefficients.")
    p.add_argument("--airframe", default="starmac", metavar="starmac|hummingbird|PATH",
                   help="built-in airframe or a TOML airframe file (default: starmac)")
    p.add_argument("--flight", default="paper", metavar="paper|hifreq|FILE",
                   help="built-in flight or a CSV of t,north,east,down,yaw (yaw in degrees) "
                        "(default: paper)")
    p.add_argument("--effects", default="none", metavar="all|none|LIST",
                   help="simulator effects: all, none, or a comma-separated list of "
                        "flapping,drag,wind,noise,delay,quantization,jitter (default: none)")
    p.add_argument("--seed", type=int, default=0, help="random seed for wind and noise (default: 0)")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the result as JSON")
    p.add_argument("--plots", type=Path, metavar="DIR", help="write PNG figures into DIR")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from airframes import AirframeError, load_airframe
    from sim import parse_effects

    from .cli import UsageError
    from .verify import FlightError, load_flight, run_verification
    from .verify.output import summary, write_json

    try:
        airframe = load_airframe(args.airframe)
        flight = load_flight(args.flight)
        effects = parse_effects(args.effects)
    except (AirframeError, FlightError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    for path in filter(None, (args.json and args.json.parent, args.plots)):
        if path.exists() and not path.is_dir():
            raise UsageError(f"{path}: not a directory")
    if args.json and not args.json.parent.exists():
        raise UsageError(f"{args.json.parent}: no such directory for --json")

    result = run_verification(airframe, flight, effects=effects, seed=args.seed)
    print(summary(result))
    if args.json:
        write_json(result, args.json)
        print(f"wrote {args.json}")
    if args.plots:
        from .verify.plots import write_plots
        for path in write_plots(result, args.plots):
            print(f"wrote {path}")
    if not result.stable:
        print("sectorpilot verify: the flight diverged", file=sys.stderr)
        return 1
    return 0
