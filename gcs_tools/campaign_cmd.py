"""``sectorpilot campaign``: many verification flights over perturbed parameters, on Dask.

The command line only: the spec, the plan, the batches, the Parquet table and the summary
are in :mod:`verification.campaign`.
"""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path


def add_parser(sub) -> None:
    p = sub.add_parser(
        "campaign", help="fly a campaign of verification flights over perturbed parameters on Dask",
        description="Fly every flight of a campaign spec (an airframe, flights, effects, and the "
                    "distributions or grids of the parameters to perturb) in batches on a Dask "
                    "cluster: a local one by default, or --scheduler. Writes one Parquet row per "
                    "flight (DIR/flights/part-*.parquet) and DIR/summary.json; run again on the "
                    "same DIR, it resumes where it stopped. See docs/campaigns.md.")
    p.add_argument("spec", type=Path, metavar="SPEC.toml", help="the campaign spec")
    p.add_argument("--out", type=Path, metavar="DIR",
                   help="output directory (default: the campaign's name, in the current directory)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="an existing Dask scheduler (e.g. tcp://host:8786); default: a local cluster")
    p.add_argument("--workers", type=int, metavar="N",
                   help="worker processes of the local cluster (default: the CPUs this process may use)")
    p.add_argument("--batch", type=int, metavar="N",
                   help="flights per Dask task (default: the spec's batch, else 64)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.set_defaults(run=run)


def run(args: argparse.Namespace) -> int:
    from verification.campaign.run import CampaignError, run_campaign
    from verification.campaign.spec import SpecError, load_spec

    from .cli import UsageError

    if args.workers is not None and args.scheduler:
        raise UsageError("--workers sizes the local cluster; an existing cluster (--scheduler) has its own")
    if args.workers is not None and args.workers < 1:
        raise UsageError(f"--workers must be at least 1, got {args.workers}")
    if args.batch is not None and args.batch < 1:
        raise UsageError(f"--batch must be at least 1, got {args.batch}")
    try:
        spec = load_spec(args.spec)
        if args.batch is not None:
            spec = replace(spec, batch=args.batch)
        out = args.out or Path(spec.name)
        spec.plan()                             # every drawn value is checked before flying
        summary = run_campaign(spec, out, args.scheduler, args.workers, spec_path=args.spec,
                               progress=not args.quiet)
    except (SpecError, CampaignError) as exc:
        raise UsageError(str(exc)) from None
    print(summary_text(summary))
    print(f"wrote {out / 'flights'}/ ({summary['n_flights']} rows) and {out / 'summary.json'}")
    return 0


def summary_text(summary: dict) -> str:
    from verification.schema import LOOP_TITLES

    n = summary["n_flights"]
    lines = [f"{summary['campaign']}: {summary['airframe']}, flights {', '.join(summary['flights'])}, "
             f"effects {', '.join(summary['effects']) or 'none'}; {n} flights, "
             f"{summary['diverged']} diverged", "",
             f"{'loop':<26}{'satisfied':>10}{'violated':>10}{'viol+stable':>12}{'margin p50':>12}"
             f"{'p95':>10}{'max':>10}"]
    for loop, s in summary["loops"].items():
        m = s["margin"] or {}
        lines.append(f"{LOOP_TITLES[loop]:<26}{s['satisfied']:>10}{s['violated']:>10}"
                     f"{s['violated_yet_stable']:>12}" + "".join(
                         f"{'-' if m.get(q) is None else format(m[q], '.3g'):>{w}}"
                         for q, w in (("median", 12), ("p95", 10), ("max", 10))))
    t = summary["tracking"]["rms_m"] or {}
    if t:
        lines += ["", f"tracking rms |zeta_d - zeta|: median {t['median']:.3g} m, p95 {t['p95']:.3g} m, "
                      f"max {t['max']:.3g} m"]
    speed = summary.get("vehicle_seconds_per_wall_s")
    lines.append(f"{summary['vehicle_seconds']:.0f} simulated vehicle-seconds in {summary['wall_s']:.1f} s"
                 + (f" ({speed:.0f} vehicle-s per wall s)" if speed else ""))
    return "\n".join(lines)
