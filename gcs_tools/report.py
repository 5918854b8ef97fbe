"""A self-contained flight report: Table II reproduced next to the paper's, tracking, verdicts.

Built from a flight log (:mod:`gcs_tools.flightlog`, each loop's final
SECTOR_STABILITY_STATUS) or from a ``sectorpilot verify --json`` document, and
written as Markdown (figures linked next to it) and HTML (figures embedded as
base64 PNG, one file).
"""

from __future__ import annotations

import base64
import html
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from airframes import BUILTIN, Airframe, AirframeError, load_airframe
from verification.schema import ESTIMATION_STATES, LOOP_NAMES, LOOP_TITLES, PAPER_FIELDS, paper_a

GAIN_FIELDS = {"angular_momentum": "k_yw", "attitude": "k_eta", "velocity": "k_vI", "position": "k_zeta"}
STATUS_TEXT = {"satisfied": "satisfied", "violated": "VIOLATED",
               "insufficient_excitation": "insufficient excitation"}
GAIN_RTOL = 1e-5
"""Logged gains are float32: relative agreement this close identifies an airframe."""


class ReportError(ValueError):
    """Input a report cannot be made from."""


@dataclass
class LoopRow:
    loop: str
    k: float | None
    a: float | None
    bound: float | None
    margin: float | None
    a_windowed: float | None
    input_energy: float | None
    status: str
    a_paper: float | None = None

    @property
    def paper_bound(self) -> float | None:
        return -1.0 / self.a_paper if self.a_paper is not None and self.a_paper < 0 else None

    @property
    def paper_margin(self) -> float | None:
        return -self.k * self.a_paper if self.a_paper is not None and self.k is not None else None

    def verdict(self) -> str:
        if self.status == "satisfied":
            if self.a is not None and self.a >= 0:
                return "satisfied (a >= 0: no finite bound)"
            return f"satisfied (margin -k a = {_fmt(self.margin, '.3g')} < 1)"
        if self.status == "violated":
            return f"VIOLATED (margin -k a = {_fmt(self.margin, '.3g')} >= 1)"
        return STATUS_TEXT.get(self.status, self.status)


@dataclass
class Report:
    title: str
    source: str
    kind: str                                   # "tlog" | "verify-json"
    rows: list[LoopRow]
    tracking: dict | None
    airframe: Airframe | None
    airframe_note: str
    facts: list[tuple[str, str]] = field(default_factory=list)
    figures: list[Path] = field(default_factory=list)
    estimation: dict | None = None              # verification.schema.estimation_errors (+ extras)
    estimation_note: str = ""                   # why there is none (one line)

    @property
    def violated(self) -> list[str]:
        return [r.loop for r in self.rows if r.status == "violated"]


def _fmt(v: float | None, fmt: str = ".4g") -> str:
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, fmt)


def _none(v):
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


def infer_airframe(gains: dict[str, float]) -> Airframe | None:
    """The built-in airframe whose Table II gains match the logged k of every loop."""
    for name in sorted(BUILTIN):
        af = load_airframe(name)
        if gains and all(math.isclose(getattr(af.control, GAIN_FIELDS[loop]), k, rel_tol=GAIN_RTOL)
                         for loop, k in gains.items() if loop in GAIN_FIELDS):
            return af
    return None


def _choose_airframe(gains: dict[str, float], requested: str | None, named: str | None = None):
    """(airframe, note). ``requested`` is --airframe; ``named`` the JSON's airframe name."""
    if requested:
        try:
            af = load_airframe(requested)
        except AirframeError as exc:
            raise ReportError(str(exc)) from None
        mismatched = [GAIN_FIELDS[loop] for loop, k in gains.items() if loop in GAIN_FIELDS
                      and not math.isclose(getattr(af.control, GAIN_FIELDS[loop]), k, rel_tol=GAIN_RTOL)]
        note = f"{af.name} (--airframe)"
        if mismatched:
            note += f"; the logged gains {', '.join(mismatched)} differ from its [control] values"
        return af, note
    if named and named.lower() in BUILTIN:
        return load_airframe(named), f"{named} (named in the verify JSON)"
    af = infer_airframe(gains)
    if af is not None:
        return af, f"{af.name} (inferred from the logged gains k_yw, k_eta, k_vI, k_zeta)"
    return None, ("unknown: the logged gains match no built-in airframe (give --airframe for the "
                  "paper's values)")


def from_log(log, requested_airframe: str | None = None, figures: list[Path] | None = None) -> Report:
    """A report from a :class:`gcs_tools.flightlog.FlightLog` (final status per loop)."""
    airframe, note = _choose_airframe(log.gains, requested_airframe)
    rows = []
    for loop in LOOP_NAMES:
        if loop not in log.loops:
            continue
        f = log.loops[loop].final
        rows.append(LoopRow(loop, _none(f["k"]), _none(f["a"]), _none(f["bound"]), _none(f["margin"]),
                            _none(f["a_windowed"]), _none(f["input_energy"]), f["status"],
                            _paper(airframe, loop)))
    last_t = max(lg.rows[-1][0] for lg in log.loops.values())
    facts = [("log", str(log.path)), ("messages", str(log.messages)),
             ("duration (last sector status)", f"{last_t:.2f} s"),
             ("airframe", note)]
    if log.modes:
        facts.append(("modes", " -> ".join(f"{m}{' (armed)' if armed else ''}" for _, m, armed in log.modes)))
    estimation = log.estimation_error()
    if estimation is not None:
        facts.append(("estimation error", f"{estimation['estimate']} against {estimation['truth']} "
                                          f"({estimation['samples']} samples; truth in the NED frame of "
                                          f"{log.home_note})"))
    return Report(title=f"sectorpilot flight report: {log.path.name}", source=str(log.path), kind="tlog",
                  rows=rows, tracking=log.tracking(), airframe=airframe, airframe_note=note, facts=facts,
                  figures=list(figures or []), estimation=estimation,
                  estimation_note=log.estimation_missing())


def load_verify_json(path: Path) -> dict:
    try:
        doc = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ReportError(f"{path}: no such file") from None
    except OSError as exc:
        raise ReportError(f"{path}: cannot read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ReportError(f"{path}: not valid JSON: {exc}") from None
    loops = doc.get("loops") if isinstance(doc, dict) else None
    if not isinstance(loops, dict) or not loops or not all(isinstance(v, dict) and "a" in v and "k" in v
                                                           for v in loops.values()):
        raise ReportError(f"{path}: not a 'sectorpilot verify --json' document (no loops with k and a)")
    return doc


def from_verify_json(doc: dict, source: str, requested_airframe: str | None = None) -> Report:
    """A report from the fields of a ``sectorpilot verify --json`` document."""
    gains = {loop: float(v["k"]) for loop, v in doc["loops"].items() if v.get("k") is not None}
    airframe, note = _choose_airframe(gains, requested_airframe, doc.get("airframe"))
    rows = []
    for loop in [n for n in LOOP_NAMES if n in doc["loops"]] + [n for n in doc["loops"] if n not in LOOP_NAMES]:
        v = doc["loops"][loop]
        paper = _paper(airframe, loop) if requested_airframe or v.get("a_paper") is None else _none(v["a_paper"])
        rows.append(LoopRow(loop, _none(v.get("k")), _none(v.get("a")), _none(v.get("bound")),
                            _none(v.get("margin")), _none(v.get("a_windowed")), _none(v.get("input_energy")),
                            str(v.get("status", "-")), paper))
    facts = [("verify JSON", source), ("airframe", note)]
    for key, label in (("flight", "flight"), ("sim_time_s", "simulated time (s)"), ("seed", "seed"),
                       ("stable", "stable")):
        if key in doc:
            facts.append((label, str(doc[key])))
    if "effects" in doc:
        facts.append(("effects", ", ".join(doc["effects"]) or "none"))
    if "state_source" in doc:
        facts.append(("state source", str(doc["state_source"])))
    tracking = doc.get("tracking") if isinstance(doc.get("tracking"), dict) else None
    estimation = doc.get("estimation") if _is_estimation(doc.get("estimation")) else None
    estimation_note = "" if estimation else (
        "the verify run flew on the ground truth: no estimation error"
        if doc.get("state_source", "ground-truth") == "ground-truth" else "no estimation error in the JSON")
    return Report(title=f"sectorpilot verification report: {doc.get('airframe', '?')}, "
                        f"flight '{doc.get('flight', '?')}'",
                  source=source, kind="verify-json", rows=rows, tracking=tracking, airframe=airframe,
                  airframe_note=note, facts=facts, estimation=estimation, estimation_note=estimation_note)


def _is_estimation(value) -> bool:
    return isinstance(value, dict) and all(
        isinstance(value.get(key), dict) and all(len(value[key].get(stat) or ()) == 3 for stat in ("rms", "max"))
        for key, _, _ in ESTIMATION_STATES)


ESTIMATION_HEAD = ("state", "RMS", "max |e|", "unit")


def estimation_rows(report: Report) -> list[list[str]]:
    """One row per state: RMS and max per axis (attitude in degrees)."""
    rows = []
    for key, title, unit in ESTIMATION_STATES:
        scale, unit = (math.degrees(1.0), "deg") if unit == "rad" else (1.0, unit)
        cells = [", ".join(format(v * scale, ".3f") for v in report.estimation[key][stat]) for stat in ("rms", "max")]
        rows.append([title, *cells, unit])
    return rows


def _estimation_extra(report: Report) -> list[str]:
    e, lines = report.estimation, []
    if isinstance(e.get("position_m"), dict):
        lines.append(f"|position error|: RMS {e['position_m']['rms']:.3f} m, max {e['position_m']['max']:.3f} m "
                     f"(horizontal {e['position_m']['horizontal_max']:.3f}, vertical "
                     f"{e['position_m']['vertical_max']:.3f})")
    if e.get("gyro_bias_error_rad_s") and e.get("accel_bias_error_m_s2"):
        lines.append("final bias error (estimate - truth): gyro "
                     + ", ".join(f"{v:.1e}" for v in e["gyro_bias_error_rad_s"]) + " rad/s, accel "
                     + ", ".join(f"{v:.3f}" for v in e["accel_bias_error_m_s2"]) + " m/s^2")
    if "align_s" in e:
        lines.append(f"alignment on the ground {e['align_s']:.2f} s, take-off {e.get('takeoff_s', 0):.2f} s "
                     "before the flight's t = 0")
    return lines


def _estimation_markdown(report: Report) -> list[str]:
    if not report.estimation:
        return [report.estimation_note or "No estimation error."]
    out = ["Estimate minus truth over the flight, per axis (N, E, D; roll, pitch, yaw).", "",
           md_row(ESTIMATION_HEAD), md_row(["---"] * len(ESTIMATION_HEAD))]
    out += [md_row(r) for r in estimation_rows(report)] + [""]
    return out + [f"- {line}" for line in _estimation_extra(report)]


def _paper(airframe: Airframe | None, loop: str) -> float | None:
    return paper_a(airframe, loop) if airframe is not None and loop in PAPER_FIELDS else None


TABLE_HEAD = ("loop (gain)", "k", "a paper", "-1/a paper", "a", "-1/a", "margin -k a", "a windowed", "verdict")


def table_rows(report: Report) -> list[list[str]]:
    return [[LOOP_TITLES.get(r.loop, r.loop), _fmt(r.k), _fmt(r.a_paper), _fmt(r.paper_bound), _fmt(r.a),
             _fmt(r.bound), _fmt(r.margin), _fmt(r.a_windowed), r.verdict()] for r in report.rows]


def _tracking_lines(report: Report) -> list[str]:
    t = report.tracking
    if not t:
        return ["No tracking data (the log has no POSITION_TARGET_LOCAL_NED / LOCAL_POSITION_NED)."]
    src = ("POSITION_TARGET_LOCAL_NED (zeta_d) matched in time to LOCAL_POSITION_NED (zeta)"
           if report.kind == "tlog" else "the verify run's trace")
    return [f"Tracking error |zeta_d - zeta| from {src}:", "",
            f"- RMS: {t['rms_m']:.4f} m", f"- max: {t['max_m']:.4f} m", f"- final: {t['final_m']:.4f} m"]


def _verdict_lines(report: Report) -> list[str]:
    lines = [f"- **{LOOP_TITLES.get(r.loop, r.loop)}**: {r.verdict()}" for r in report.rows]
    if report.violated:
        lines += ["", "Corollary 1 is sufficient, not necessary: a violated loop does not mean the "
                      "vehicle was unstable."]
    return lines


def md_row(cells) -> str:
    """One Markdown table row."""
    return "| " + " | ".join(cells) + " |"


def figure_html(path: Path) -> str:
    """A PNG embedded in the page (base64), with its file name as the caption."""
    data = base64.b64encode(Path(path).read_bytes()).decode("ascii")
    e = html.escape
    return (f'<figure><img alt="{e(Path(path).stem)}" src="data:image/png;base64,{data}">'
            f"<figcaption>{e(Path(path).name)}</figcaption></figure>")


def to_markdown(report: Report, figure_dir: Path | None = None) -> str:
    row = md_row
    out = [f"# {report.title}", ""]
    out += [f"- {k}: {v}" for k, v in report.facts] + [""]
    source = ("each loop's final SECTOR_STABILITY_STATUS" if report.kind == "tlog" else "the verify JSON")
    out += ["## Table II, reproduced", "",
            f"k and a from {source}; the paper's a from the airframe's [paper] section. "
            "Corollary 1 holds when margin -k a < 1 (or a >= 0).", ""]
    out += [row(TABLE_HEAD), row(["---"] * len(TABLE_HEAD))] + [row(r) for r in table_rows(report)] + [""]
    out += ["## Tracking", ""] + _tracking_lines(report) + [""]
    out += ["## Verdicts", ""] + _verdict_lines(report) + [""]
    out += ["## Estimation error (estimate vs truth)", ""] + _estimation_markdown(report) + [""]
    if report.figures:
        out += ["## Figures", ""]
        for path in report.figures:
            rel = path.name if figure_dir is None else Path(path).relative_to(figure_dir).as_posix()
            out += [f"![{path.stem}]({rel})", ""]
    return "\n".join(out)


CSS = """body{font-family:system-ui,sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:1em 0}th,td{border:1px solid #bbb;padding:4px 8px}
td.num{text-align:right;font-family:monospace}th{background:#eee}tr.violated td{background:#fdd}
img{max-width:100%;border:1px solid #ddd;margin:0.5em 0}.bad{color:#b00;font-weight:bold}"""


def to_html(report: Report) -> str:
    e = html.escape
    parts = ["<!DOCTYPE html>", "<html lang=\"en\"><head><meta charset=\"utf-8\">",
             f"<title>{e(report.title)}</title><style>{CSS}</style></head><body>",
             f"<h1>{e(report.title)}</h1>", "<ul>"]
    parts += [f"<li>{e(k)}: {e(v)}</li>" for k, v in report.facts] + ["</ul>"]
    parts += ["<h2>Table II, reproduced</h2>",
              "<p>k and a from " + ("each loop's final SECTOR_STABILITY_STATUS" if report.kind == "tlog"
                                    else "the verify JSON") +
              "; the paper's a from the airframe's [paper] section. Corollary 1 holds when "
              "margin &minus;k&nbsp;a &lt; 1 (or a &ge; 0).</p>", "<table><tr>"]
    parts += [f"<th>{e(h)}</th>" for h in TABLE_HEAD] + ["</tr>"]
    for r, cells in zip(report.rows, table_rows(report)):
        cls = ' class="violated"' if r.status == "violated" else ""
        parts.append(f"<tr{cls}><td>{e(cells[0])}</td>" + "".join(f'<td class="num">{e(c)}</td>' for c in cells[1:-1])
                     + f"<td>{e(cells[-1])}</td></tr>")
    parts.append("</table>")
    parts += ["<h2>Tracking</h2>"]
    t = report.tracking
    if t:
        parts.append(f"<p>{e(_tracking_lines(report)[0])}</p><table>"
                     f"<tr><th>RMS (m)</th><th>max (m)</th><th>final (m)</th></tr>"
                     f"<tr><td class=\"num\">{t['rms_m']:.4f}</td><td class=\"num\">{t['max_m']:.4f}</td>"
                     f"<td class=\"num\">{t['final_m']:.4f}</td></tr></table>")
    else:
        parts.append(f"<p>{e(_tracking_lines(report)[0])}</p>")
    parts += ["<h2>Verdicts</h2>", "<ul>"]
    for r in report.rows:
        cls = ' class="bad"' if r.status == "violated" else ""
        parts.append(f"<li><b>{e(LOOP_TITLES.get(r.loop, r.loop))}</b>: <span{cls}>{e(r.verdict())}</span></li>")
    parts.append("</ul>")
    if report.violated:
        parts.append("<p>Corollary 1 is sufficient, not necessary: a violated loop does not mean the vehicle "
                     "was unstable.</p>")
    parts.append("<h2>Estimation error (estimate vs truth)</h2>")
    if report.estimation:
        parts.append("<p>Estimate minus truth over the flight, per axis (N, E, D; roll, pitch, yaw).</p><table><tr>"
                     + "".join(f"<th>{e(h)}</th>" for h in ESTIMATION_HEAD) + "</tr>")
        parts += [f"<tr><td>{e(r[0])}</td>" + "".join(f'<td class="num">{e(c)}</td>' for c in r[1:3])
                  + f"<td>{e(r[3])}</td></tr>" for r in estimation_rows(report)]
        parts.append("</table><ul>" + "".join(f"<li>{e(line)}</li>" for line in _estimation_extra(report)) + "</ul>")
    else:
        parts.append(f"<p>{e(report.estimation_note or 'No estimation error.')}</p>")
    if report.figures:
        parts.append("<h2>Figures</h2>")
        parts += [figure_html(path) for path in report.figures]
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"


def write_pages(out_dir: Path, markdown: str, page: str) -> list[Path]:
    """report.md and report.html in ``out_dir`` (next to the figures)."""
    paths = [Path(out_dir) / "report.md", Path(out_dir) / "report.html"]
    paths[0].write_text(markdown + "\n", encoding="utf-8")
    paths[1].write_text(page, encoding="utf-8")
    return paths


def write_report(report: Report, out_dir: Path) -> list[Path]:
    """report.md and report.html in ``out_dir`` (next to the figures)."""
    return write_pages(out_dir, to_markdown(report, Path(out_dir)), to_html(report))
