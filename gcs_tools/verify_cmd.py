"""``sectorpilot verify``: the in-process verification flight (Table II).

The command line only: the flight, its result, JSON document and figures are in
:mod:`verification`.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from verification.schema import LOOP_NAMES, LOOP_TITLES, paper_a, write_json

if TYPE_CHECKING:
    from verification.run import VerificationResult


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
    p.add_argument("--seed", type=int, default=0, help="random seed for wind, noise and the sensors "
                   "(default: 0)")
    p.add_argument("--state-source", default="ground-truth", metavar="ground-truth|estimator",
                   help="what the controller flies on: the simulator's measured state (the paper's "
                        "Table II) or the EKF on the simulated IMU, GPS, barometer and magnetometer, "
                        "aligned on the ground before the flight (default: ground-truth)")
    p.add_argument("--param", action="append", default=[], metavar="NAME=VALUE",
                   help="an autopilot parameter for the controller, the monitor or the estimator, "
                        "e.g. EKF2_HGT_REF=1 (repeatable; docs/params.md)")
    p.add_argument("--json", type=Path, metavar="PATH", help="write the result as JSON")
    p.add_argument("--plots", type=Path, metavar="DIR", help="write PNG figures into DIR")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from airframes import AirframeError, load_airframe
    from autopilot.flights import FlightError, load_flight
    from autopilot.params import ParamError, ParamStore
    from sim import parse_effects
    from verification.run import ESTIMATOR, ESTIMATOR_PARAMS, STATE_SOURCES, VerificationError, run_verification

    from .cli import UsageError

    try:
        airframe = load_airframe(args.airframe)
        flight = load_flight(args.flight)
        effects = parse_effects(args.effects)
    except (AirframeError, FlightError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if args.state_source not in STATE_SOURCES:
        raise UsageError(f"--state-source {args.state_source!r}: must be one of {', '.join(STATE_SOURCES)}")
    params = ParamStore(airframe)
    if args.state_source == ESTIMATOR:
        for name, value in ESTIMATOR_PARAMS.items():
            params.set(name, value)
    for text in args.param:
        name, eq, value = text.partition("=")
        try:
            if not eq:
                raise ParamError(f"expected NAME=VALUE (e.g. EKF2_HGT_REF=1), got {text!r}")
            try:
                number = float(value)
            except ValueError:
                raise ParamError(f"expected a number, got {value.strip()!r}") from None
            params.set(name.strip().upper(), number)
        except ParamError as exc:
            raise UsageError(f"--param {text}: {exc}") from None
    for path in filter(None, (args.json and args.json.parent, args.plots)):
        if path.exists() and not path.is_dir():
            raise UsageError(f"{path}: not a directory")
    if args.json and not args.json.parent.exists():
        raise UsageError(f"{args.json.parent}: no such directory for --json")

    try:
        result = run_verification(airframe, flight, effects=effects, seed=args.seed, params=params,
                                  state_source=args.state_source)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    except VerificationError as exc:
        print(f"sectorpilot verify: {exc}", file=sys.stderr)
        return 1
    print(summary(result))
    if args.json:
        write_json(result, args.json)
        print(f"wrote {args.json}")
    if args.plots:
        from verification.plots import write_plots
        for path in write_plots(result, args.plots):
            print(f"wrote {path}")
    if not result.stable:
        print("sectorpilot verify: the flight diverged", file=sys.stderr)
        return 1
    return 0


def _num(value: float | None, width: int = 10, fmt: str = ".4g") -> str:
    """Right-aligned in ``width`` with at least one space before it."""
    return " " + f"{'-' if value is None else format(value, fmt):>{width - 1}}"


def table_ii(result: VerificationResult) -> str:
    """The reproduced Table II next to the paper's, one loop a row."""
    head = (f"{'loop':<26}{'k':>10}{'a paper':>10}{'a':>10}{'-1/a':>10}{'margin':>10}"
            f"{'a window':>10}  verdict")
    rows = [head, "-" * len(head)]
    for r in result.reports:
        title = LOOP_TITLES[LOOP_NAMES[r.loop]]
        rows.append(f"{title:<26}{_num(r.k)}{_num(paper_a(result.airframe, r.loop))}{_num(r.a)}"
                    f"{_num(r.bound)}{_num(r.margin)}{_num(r.a_windowed)}  "
                    f"{r.status.label}")
    return "\n".join(rows)


def estimation_table(errors: dict) -> str:
    """The estimation error per state and axis (estimate minus truth over the flight)."""
    head = f"{'estimation error':<26}{'rms':>30}{'max |e|':>30}"
    rows = [head, "-" * len(head)]
    for key, title, scale, unit, fmt in (("position_ned_m", "position N, E, D", 1.0, "m", ".3f"),
                                         ("velocity_ned_m_s", "velocity N, E, D", 1.0, "m/s", ".3f"),
                                         ("euler_rad", "roll, pitch, yaw", math.degrees(1.0), "deg",
                                          ".2f")):
        cells = [" ".join(format(v * scale, fmt) for v in errors[key][stat]) + f" {unit}"
                 for stat in ("rms", "max")]
        rows.append(f"{title:<26}{cells[0]:>30}{cells[1]:>30}")
    g = " ".join(f"{v:.1e}" for v in errors["gyro_bias_error_rad_s"])
    a = " ".join(f"{v:.3f}" for v in errors["accel_bias_error_m_s2"])
    rows += [f"final bias error: gyro {g} rad/s, accel {a} m/s^2",
             f"alignment on the ground {errors['align_s']:.2f} s, take-off and hover "
             f"{errors['takeoff_s']:.2f} s before the flight's t = 0"]
    return "\n".join(rows)


def summary(result: VerificationResult) -> str:
    tr = result.tracking()
    effects = ", ".join(sorted(result.effects)) or "none"
    lines = [
        f"{result.airframe.name}, flight '{result.flight.name}' ({result.flight.description}), "
        f"effects: {effects}, seed {result.seed}, state source: {result.state_source}",
        "",
        table_ii(result),
        "",
        f"tracking error |zeta_d - zeta| (zeta the truth): rms {tr['rms_m']:.4f} m, "
        f"max {tr['max_m']:.4f} m, final {tr['final_m']:.4f} m",
    ]
    errors = result.estimation_errors()
    if errors is not None:
        lines += ["", estimation_table(errors), ""]
    sim_s = result.sim_time_s + result.preflight_s
    lines.append(f"sim time {sim_s:.2f} s, wall time {result.wall_time_s:.2f} s, "
                 f"{result.real_time_ratio:.1f}x real time")
    if not result.stable:
        lines.append(f"DIVERGED at t = {result.sim_time_s:.2f} s")
    return "\n".join(lines)
