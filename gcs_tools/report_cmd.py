"""``sectorpilot report``: a Markdown + HTML report of a flight log or a verify JSON."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report", help="write a Markdown + HTML report (Table II, tracking, verdicts) of a .tlog or verify JSON",
        description="Reproduce Table II (k, a, -1/a, margin and the Corollary 1 verdict per loop, from each "
                    "loop's final SECTOR_STABILITY_STATUS) next to the paper's values, with the tracking "
                    "statistics of |zeta_d - zeta| and the figures. Writes report.md (linking the PNGs "
                    "next to it) and report.html (one self-contained file, figures embedded). A "
                    "'sectorpilot verify --json' file is reported from its fields (no figures).")
    p.add_argument("input", type=Path, metavar="LOG.tlog|VERIFY.json",
                   help="a telemetry log written by the autopilot, or the output of sectorpilot verify --json")
    p.add_argument("--out", type=Path, default=Path("."), metavar="DIR",
                   help="directory for report.md, report.html and the figures (default: the current directory)")
    p.add_argument("--airframe", metavar="starmac|hummingbird|PATH",
                   help="airframe whose [paper] values to compare with (default: inferred from the logged gains)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(run=run)


def _is_json(path: Path) -> bool:
    if path.suffix.lower() == ".json":
        return True
    try:
        with open(path, "rb") as f:
            return f.read(64).lstrip()[:1] == b"{"
    except OSError:
        return False


def run(args: argparse.Namespace) -> int:
    from .cli import UsageError
    from .flightlog import LogError, read_log, write_figures
    from .plot_cmd import check_out_dir
    from .report import ReportError, from_log, from_verify_json, load_verify_json, write_report

    if not args.input.exists():
        raise UsageError(f"{args.input}: no such file")
    if not args.input.is_file():
        raise UsageError(f"{args.input}: not a file")
    check_out_dir(args.out)
    try:
        if _is_json(args.input):
            report = from_verify_json(load_verify_json(args.input), str(args.input), args.airframe)
        else:
            log = read_log(args.input, progress=not args.quiet)
            report = from_log(log, args.airframe)      # checks --airframe before drawing
            figures = write_figures(log, args.out, progress=not args.quiet)
            report.figures = [f.path for f in figures]
    except (LogError, ReportError) as exc:
        raise UsageError(str(exc)) from None
    for path in write_report(report, args.out):
        print(f"wrote {path}")
    return 0
