"""The report of a campaign directory (``sectorpilot campaign``): Markdown and HTML.

Per loop: the flights satisfying and violating Corollary 1, those violating it yet stable,
the margins and the times of the first violation; the tracking error; and the figures of
:mod:`verification.campaign.figures` (stability maps over two parameters, margin
histograms, tracking error against a parameter). The report is written as a list of blocks
rendered twice, as Markdown (figures linked) and as one self-contained HTML page (figures
embedded), like the flight report of :mod:`gcs_tools.report`.
"""

from __future__ import annotations

import html
from dataclasses import dataclass, field
from pathlib import Path

from verification.schema import LOOP_NAMES, LOOP_TITLES

from .report import CSS, ReportError, _fmt, figure_html, md_row, write_pages


@dataclass
class CampaignReport:
    title: str
    blocks: list[tuple[str, object]] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)

    def add(self, kind: str, content) -> None:
        self.blocks.append((kind, content))


def _pct(n: int, total: int) -> str:
    return f"{n} ({100.0 * n / total:.1f} %)" if total else str(n)


def choose_parameters(spec: dict, map_: str | None, versus: str | None) -> tuple[list[str], str | None]:
    """The two parameters of the stability maps and the one of the tracking figure."""
    params = spec["parameters"]
    order = [n for n, p in params.items() if p["distribution"] == "grid"] + \
            [n for n, p in params.items() if p["distribution"] != "grid"]
    if map_:
        chosen = [n.strip() for n in map_.split(",")]
        if len(chosen) != 2:
            raise ReportError(f"--map needs two parameters X,Y, got {map_!r}")
        for n in chosen:
            if n not in params:
                raise ReportError(f"--map: {n!r} is not a parameter of this campaign "
                                  f"({', '.join(params) or 'none'})")
    else:
        chosen = order[:2]
    if versus and versus not in params:
        raise ReportError(f"--versus: {versus!r} is not a parameter of this campaign "
                          f"({', '.join(params) or 'none'})")
    random = [n for n, p in params.items() if p["distribution"] != "grid"]
    return chosen, versus or (random + order + [None])[0]


def build(out: Path, figure_dir: Path, map_: str | None = None, versus: str | None = None,
          flight: str | None = None) -> CampaignReport:
    """The report of the campaign in ``out``; draws its figures into ``figure_dir``."""
    from verification.campaign.figures import margin_histograms, stability_maps, tracking_figure
    from verification.campaign.run import CampaignError, load_manifest, read_table
    from verification.campaign.summary import column, summarise

    try:
        manifest = load_manifest(out)
    except CampaignError as exc:
        raise ReportError(str(exc)) from None
    spec = manifest["spec"]
    parts = sorted((out / "flights").glob("part-*.parquet"))
    if not parts:
        raise ReportError(f"{out}: no flights written yet")
    table = read_table(out)
    summary = summarise(spec, table, manifest.get("runs", []))
    chosen, versus = choose_parameters(spec, map_, versus)
    flights = spec["flights"]
    if flight is not None and flight not in flights:
        raise ReportError(f"--flight: {flight!r} is not a flight of this campaign ({', '.join(flights)})")
    shown = flight or flights[0]
    report = CampaignReport(f"sectorpilot campaign report: {spec['name']}")
    n = summary["n_flights"]
    complete = len(parts) == manifest["batches"]
    facts = [f"airframe: {spec['airframe']}", f"flights: {', '.join(flights)}",
             f"effects: {', '.join(spec['effects']) or 'none'}",
             f"flights flown: {n}" + ("" if complete else
                                      f" of {spec['n_flights']} ({len(parts)} of {manifest['batches']} "
                                      "batches written: the campaign is not complete)"),
             f"samples: {spec['samples']} per grid point, {spec['grid_points']} grid point(s); seed {spec['seed']}"]
    for name, p in spec["parameters"].items():
        facts.append(f"{name} ({p['unit'] or '-'}): {_describe(p)}")
    if summary["wall_s"]:
        facts.append(f"wall time: {summary['wall_s']:.1f} s over {len(summary['runs'])} run(s), "
                     f"{summary['vehicle_seconds']:.0f} simulated vehicle-seconds "
                     f"({summary['vehicle_seconds_per_wall_s']:.0f} per wall second)")
    report.add("ul", facts)
    report.add("h2", "Corollary 1 per loop")
    report.add("p", "The cumulative verdict of each loop at the end of each flight (the paper's eq. 18). "
                    "'violated yet stable': the loop left its sector and the vehicle flew on without "
                    "diverging; 'windowed ever violated': the windowed estimate violated the corollary at "
                    "some time. Margins are -k a; below 1 the corollary holds.")
    head = ["loop (gain)", "satisfied", "violated", "insufficient excitation", "violated yet stable",
            "windowed ever violated", "margin median", "margin p95", "margin max",
            "first violation median (s)"]
    rows = []
    for loop in LOOP_NAMES:
        s = summary["loops"][loop]
        m, t = s["margin"] or {}, s["first_violation_s"] or {}
        rows.append([LOOP_TITLES[loop], _pct(s["satisfied"], n), _pct(s["violated"], n),
                     _pct(s["insufficient_excitation"], n), _pct(s["violated_yet_stable"], n),
                     _pct(s["windowed_ever_violated"], n), _fmt(m.get("median")), _fmt(m.get("p95")),
                     _fmt(m.get("max")), _fmt(t.get("median"))])
    report.add("table", (head, rows))
    report.add("p", f"Diverged: {_pct(summary['diverged'], n)} of the flights (tracking error over "
                    "50 m or tilt over 85 degrees, as in sectorpilot verify).")
    report.add("h2", "Tracking")
    rows = []
    for key, label in (("rms_m", "RMS"), ("max_m", "max"), ("final_m", "final")):
        q = summary["tracking"][key] or {}
        rows.append([label] + [_fmt(q.get(k)) for k in ("min", "p05", "median", "p95", "max")])
    report.add("table", (["tracking error (m)", "min", "p05", "median", "p95", "max"], rows))
    report.add("p", "Corollary 1 is sufficient, not necessary: a violated loop does not mean the "
                    "vehicle was unstable.")

    mine = table.filter(column(table, "flight") == shown) if len(flights) > 1 else table
    title = f"{spec['airframe']}, {spec['name']}" + (f", flight {shown}" if len(flights) > 1 else "")
    grids = {name: p.get("values") for name, p in spec["parameters"].items() if p["distribution"] == "grid"}
    units = {name: p["unit"] for name, p in spec["parameters"].items()}
    figures = []
    if len(chosen) == 2:
        figures.append(stability_maps(figure_dir / "stability_map.png", title, mine, *chosen, grids, units))
        figures.append(stability_maps(figure_dir / "stability_map_margin.png", title, mine, *chosen, grids, units,
                                      margin=True))
    figures.append(margin_histograms(figure_dir / "margins.png", title, mine))
    if versus:
        figures.append(tracking_figure(figure_dir / f"tracking_vs_{versus}.png", title, mine, versus, units))
    report.add("h2", "Figures")
    if len(chosen) < 2:
        report.add("p", "No stability map: it needs two perturbed parameters.")
    elif len(flights) > 1:
        report.add("p", f"The figures show flight {shown} (--flight chooses another).")
    for f in figures:
        report.add("figure", f.path)
        report.figures.append(f.path)
    return report


def _describe(p: dict) -> str:
    args = p["args"]
    text = {"uniform": lambda: f"uniform [{args[0]:g}, {args[1]:g}]",
            "normal": lambda: f"normal (mean {args[0]:g}, std {args[1]:g})",
            "grid": lambda: "grid " + ", ".join(f"{a:g}" for a in args)}[p["distribution"]]()
    return f"{text}, relative to the nominal {p['nominal']:g}" if p["relative"] else text


def to_markdown(report: CampaignReport, figure_dir: Path) -> str:
    out = [f"# {report.title}", ""]
    for kind, content in report.blocks:
        if kind == "h2":
            out += [f"## {content}", ""]
        elif kind == "p":
            out += [content, ""]
        elif kind == "ul":
            out += [f"- {item}" for item in content] + [""]
        elif kind == "table":
            head, rows = content
            out += [md_row(head), md_row(["---"] * len(head))] + [md_row(r) for r in rows] + [""]
        elif kind == "figure":
            out += [f"![{Path(content).stem}]({Path(content).relative_to(figure_dir).as_posix()})", ""]
    return "\n".join(out)


def to_html(report: CampaignReport) -> str:
    e = html.escape
    parts = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
             f"<title>{e(report.title)}</title><style>{CSS}</style></head><body>",
             f"<h1>{e(report.title)}</h1>"]
    for kind, content in report.blocks:
        if kind in ("h2", "p"):
            parts.append(f"<{kind}>{e(content)}</{kind}>")
        elif kind == "ul":
            parts += ["<ul>"] + [f"<li>{e(item)}</li>" for item in content] + ["</ul>"]
        elif kind == "table":
            head, rows = content
            parts.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
            parts += ["<tr><td>" + e(r[0]) + "</td>" + "".join(f'<td class="num">{e(c)}</td>' for c in r[1:])
                      + "</tr>" for r in rows]
            parts.append("</table>")
        elif kind == "figure":
            parts.append(figure_html(content))
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_campaign_report(report: CampaignReport, out_dir: Path) -> list[Path]:
    return write_pages(out_dir, to_markdown(report, Path(out_dir)), to_html(report))
