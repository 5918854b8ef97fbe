"""``sectorpilot plot``: PNG figures from a flight log (cf. the paper's Figs. 7-9)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "plot", help="draw the trajectory, tracking error and sector coefficients of a .tlog",
        description="Read a sectorpilot .tlog and write trajectory.png (position against the "
                    "conditioned setpoint per axis, cf. Fig. 7), tracking_error.png (zeta_d - zeta per "
                    "axis, cf. Figs. 8-9) and sector.png (each loop's a against the Corollary 1 "
                    "limit -1/k over time).")
    p.add_argument("log", type=Path, metavar="LOG.tlog", help="a telemetry log written by the autopilot")
    p.add_argument("--out", type=Path, default=Path("."), metavar="DIR",
                   help="directory for the PNG files (default: the current directory)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(run=run)


def check_out_dir(path: Path) -> None:
    from .cli import UsageError
    if path.exists() and not path.is_dir():
        raise UsageError(f"{path}: not a directory")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise UsageError(f"{path}: cannot create directory: {exc.strerror or exc}") from None


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError
    from .flightlog import LogError, read_log, write_figures

    check_out_dir(args.out)
    try:
        log = read_log(args.log, progress=not args.quiet)
    except LogError as exc:
        raise UsageError(str(exc)) from None
    for fig in write_figures(log, args.out, progress=not args.quiet):
        print(f"wrote {fig.path}")
    return 0
