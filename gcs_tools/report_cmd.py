"""``sectorpilot report``: a Markdown + HTML report of a flight log, a verify JSON or a campaign."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "report", help="write a Markdown + HTML report (Table II, tracking, verdicts) of a .tlog, a verify "
                       "JSON or a campaign directory",
        description="Reproduce Table II (k, a, -1/a, margin and the Corollary 1 verdict per loop, from each "
                    "loop's final SECTOR_STABILITY_STATUS) next to the paper's values, with the tracking "
                    "statistics of |zeta_d - zeta| and the figures. Writes report.md (linking the PNGs "
                    "next to it) and report.html (one self-contained file, figures embedded). A "
                    "'sectorpilot verify --json' file is reported from its fields (no figures). A "
                    "'sectorpilot campaign' directory gets the verdict counts per loop, margins, "
                    "tracking, stability maps over two parameters (--map), margin histograms and the "
                    "tracking error against a parameter (--versus).")
    p.add_argument("input", type=Path, metavar="LOG.tlog|VERIFY.json|CAMPAIGN",
                   help="a telemetry log written by the autopilot, the output of sectorpilot verify --json, "
                        "or the output directory of sectorpilot campaign")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="directory for report.md, report.html and the figures (default: the current "
                        "directory; for a campaign, its directory)")
    p.add_argument("--airframe", metavar="starmac|hummingbird|PATH",
                   help="airframe whose [paper] values to compare with (default: inferred from the logged gains)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--map", metavar="X,Y", help="campaign: the two parameters of the stability maps "
                   "(default: the grid parameters first, then the drawn ones, in the spec's order)")
    p.add_argument("--versus", metavar="PARAMETER", help="campaign: the parameter the tracking error is "
                   "plotted against (default: the first drawn one)")
    p.add_argument("--flight", metavar="NAME", help="campaign of several flights: the one the figures show "
                   "(default: the first)")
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
    if args.input.is_dir():
        return _campaign(args)
    if not args.input.is_file():
        raise UsageError(f"{args.input}: not a file")
    for option in ("map", "versus", "flight"):
        if getattr(args, option):
            raise UsageError(f"--{option} is for a campaign directory")
    args.out = args.out or Path(".")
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


def _campaign(args: argparse.Namespace) -> int:
    from .cli import UsageError
    from .plot_cmd import check_out_dir
    from .report import ReportError
    from .report_campaign import build, write_campaign_report

    out = args.out or args.input
    check_out_dir(out)
    try:
        report = build(args.input, out, args.map, args.versus, args.flight)
    except ReportError as exc:
        raise UsageError(str(exc)) from None
    for path in [*report.figures, *write_campaign_report(report, out)]:
        print(f"wrote {path}")
    return 0
