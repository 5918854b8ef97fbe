"""`sectorpilot plot` and `sectorpilot report` on a real SITL flight log and on a verify JSON."""

from __future__ import annotations

import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from pymavlink import mavutil

from airframes import load_airframe
from gcs_tools.cli import main
from gcs_tools.flightlog import read_log, write_figures
from verification.schema import LOOP_NAMES

from .flight_log_fixture import FLIGHT_CSV, FLIGHT_END_S, flight_log  # noqa: F401 (fixture)

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def sectorpilot(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "gcs_tools", *map(str, args)], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


def independent_final_status(tlog: Path) -> dict[int, object]:
    """Each loop's last SECTOR_STABILITY_STATUS, read with plain pymavlink."""
    conn = mavutil.mavlink_connection(str(tlog), dialect="sectorpilot")
    final = {}
    while (m := conn.recv_match(type="SECTOR_STABILITY_STATUS")) is not None:
        final[m.loop] = m
    conn.close()
    return final


def assert_png(path: Path) -> None:
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE, path
    assert len(data) > 20_000, (path, len(data))         # a drawn figure, not an empty canvas


def test_plot_writes_three_figures_with_data(flight_log, tmp_path, capsys):  # noqa: F811
    out = tmp_path / "figs"
    assert main(["plot", str(flight_log), "--out", str(out)]) == 0       # in process: matplotlib loads once
    stdout = capsys.readouterr().out
    # and the estimate against the truth: the .tlog always records HIL_STATE_QUATERNION
    names = {"trajectory.png", "tracking_error.png", "sector.png", "estimation.png"}
    assert {p.name for p in out.iterdir()} == names
    for name in names:
        assert_png(out / name)
        assert f"wrote {out / name}" in stdout
    # the figures' data, as drawn (the plotting module reads it back from the axes)
    log = read_log(flight_log, progress=False)
    figs = {f.path.name: f for f in write_figures(log, tmp_path / "again", progress=False)}
    traj = figs["trajectory.png"].lines
    x, north = traj["north/position zeta"]
    assert x[-1] >= FLIGHT_END_S and north.max() > 0.9                 # it flew the 1 m step
    _, target_north = traj["north/conditioned setpoint zeta_d"]
    assert target_north.max() == pytest.approx(1.0, abs=0.02)
    _, e_north = figs["tracking_error.png"].lines["north/e_north"]
    assert np.abs(e_north).max() > 0.05 and figs["tracking_error.png"].points() > 50
    sector = figs["sector.png"].lines
    for title in ("angular momentum (k_yw)", "attitude (k_eta)", "inertial velocity (k_vI)", "position (k_zeta)"):
        _, a = sector[f"{title}/a (eq. 18, cumulative)"]
        assert np.isfinite(a).sum() > 10
        limit = [v for k, v in sector.items() if k.startswith(f"{title}/limit -1/k")]
        assert len(limit) == 1
    k_zeta = load_airframe("hummingbird").control.k_zeta
    (_, lim), = [v for k, v in sector.items() if k.startswith("position (k_zeta)/limit")]
    assert lim[0] == pytest.approx(-1 / k_zeta, rel=1e-5)


def _table(md: str) -> dict[str, list[str]]:
    rows = {}
    for line in md.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if line.startswith("| ") and "(k_" in cells[0]:
            rows[cells[0]] = cells
    return rows


def test_report_table_ii_matches_the_logs_final_sector_status(flight_log, tmp_path):  # noqa: F811
    out = tmp_path / "report"
    proc = sectorpilot("report", flight_log, "--out", out)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split("\n")[:2] == [f"wrote {out / 'report.md'}", f"wrote {out / 'report.html'}"]
    md = (out / "report.md").read_text()
    page = (out / "report.html").read_text()
    assert "Hummingbird (inferred from the logged gains" in md
    rows = _table(md)
    assert len(rows) == 4
    final = independent_final_status(flight_log)
    paper = load_airframe("hummingbird").paper
    titles = ["angular momentum (k_yw)", "attitude (k_eta)", "inertial velocity (k_vI)", "position (k_zeta)"]
    for loop, (title, a_paper) in enumerate(zip(titles, (paper.a_yw, paper.a_eta, paper.a_vI, paper.a_zeta))):
        m = final[loop]
        _, k, pa, pbound, a, bound, margin, aw, verdict = rows[title]
        assert float(k) == pytest.approx(m.k, rel=1e-3)
        assert float(pa) == pytest.approx(a_paper)
        assert float(pbound) == pytest.approx(-1 / a_paper, rel=1e-3)
        assert float(a) == pytest.approx(m.a, rel=1e-3)
        assert math.isnan(m.bound) and bound == "-" or float(bound) == pytest.approx(m.bound, rel=1e-3)
        assert float(margin) == pytest.approx(m.margin, rel=1e-3, abs=1e-6)
        assert float(aw) == pytest.approx(m.a_windowed, rel=1e-3)
        expected = {0: "insufficient excitation", 1: "satisfied", 2: "VIOLATED"}[m.status]
        assert verdict.startswith(expected)
        assert title in page
    # tracking statistics, recomputed here from the raw messages
    conn = mavutil.mavlink_connection(str(flight_log), dialect="sectorpilot")
    pos, tgt = {}, {}
    while (m := conn.recv_match(type=["LOCAL_POSITION_NED", "POSITION_TARGET_LOCAL_NED"])) is not None:
        (pos if m.get_type() == "LOCAL_POSITION_NED" else tgt)[m.time_boot_ms] = (m.x, m.y, m.z)
    common = sorted(set(pos) & set(tgt))
    assert len(common) > 50
    e = np.linalg.norm(np.array([tgt[t] for t in common]) - np.array([pos[t] for t in common]), axis=1)
    stats = dict(re.findall(r"- (RMS|max|final): ([\d.]+) m", md))
    assert float(stats["RMS"]) == pytest.approx(np.sqrt(np.mean(e ** 2)), abs=2e-4)
    assert float(stats["max"]) == pytest.approx(e.max(), abs=2e-4)
    assert float(stats["final"]) == pytest.approx(e[-1], abs=2e-4)
    # Markdown links the PNGs next to it; the HTML embeds them (one file)
    for name in ("trajectory.png", "tracking_error.png", "sector.png", "estimation.png"):
        assert f"]({name})" in md
        assert_png(out / name)
    assert page.count('src="data:image/png;base64,iVBORw0KGgo') == 4
    assert "<table>" in page and "Table II" in page


def test_report_on_a_verify_json(tmp_path):
    flight = tmp_path / "flight.csv"
    flight.write_text(FLIGHT_CSV)
    verify = sectorpilot("verify", "--airframe", "starmac", "--flight", flight, "--json", tmp_path / "v.json")
    assert verify.returncode == 0, verify.stderr
    doc = json.loads((tmp_path / "v.json").read_text())
    proc = sectorpilot("report", tmp_path / "v.json", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    md = (tmp_path / "r" / "report.md").read_text()
    rows = _table(md)
    assert [r[0] for r in rows.values()] == ["angular momentum (k_yw)", "attitude (k_eta)",
                                             "inertial velocity (k_vI)", "position (k_zeta)"]
    for key, cells in zip(LOOP_NAMES, rows.values()):
        loop = doc["loops"][key]
        assert float(cells[1]) == pytest.approx(loop["k"], rel=1e-3)
        assert float(cells[2]) == pytest.approx(loop["a_paper"], rel=1e-3)
        assert float(cells[4]) == pytest.approx(loop["a"], rel=1e-3)
        assert cells[-1].lower().startswith(loop["status"].replace("_", " "))
    assert f"RMS: {doc['tracking']['rms_m']:.4f} m" in md
    assert "STARMAC" in md or "starmac" in md
    assert (tmp_path / "r" / "report.html").read_text().startswith("<!DOCTYPE html>")


def _one_line_error(proc, command: str):
    assert proc.returncode == 2, (proc.returncode, proc.stdout, proc.stderr)
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"sectorpilot {command}: error: "), proc.stderr
    assert "Traceback" not in proc.stderr and proc.stdout == ""


def test_bad_inputs_exit_2_with_one_line(tmp_path, flight_log, capsys):  # noqa: F811
    # a log with MAVLink but no stability messages: keep only the HEARTBEATs of the real log
    conn = mavutil.mavlink_connection(str(flight_log), dialect="sectorpilot")
    no_sector = tmp_path / "no-sector.tlog"
    with open(no_sector, "wb") as f:
        while (m := conn.recv_match(type="HEARTBEAT")) is not None:
            f.write(int(m._timestamp * 1e6).to_bytes(8, "big") + m.get_msgbuf())
    conn.close()
    garbage = tmp_path / "garbage.tlog"
    garbage.write_bytes(b"\x00" * 1000)
    unreadable = tmp_path / "unreadable.tlog"
    unreadable.write_bytes(flight_log.read_bytes())
    unreadable.chmod(0)
    (tmp_path / "bad.json").write_text('{"loops": 3}')
    (tmp_path / "broken.json").write_text('{"loops": ')
    out = ["--out", str(tmp_path / "out")]
    cases = [("plot", no_sector), ("report", no_sector), ("plot", garbage), ("report", garbage),
             ("plot", tmp_path / "missing.tlog"), ("report", tmp_path / "missing.json"),
             ("report", tmp_path), ("report", tmp_path / "bad.json"), ("report", tmp_path / "broken.json")]
    if os.geteuid() != 0:                       # root reads anything
        cases += [("plot", unreadable), ("report", unreadable)]
    cases = [(c, [str(p), *out]) for c, p in cases]
    cases += [("report", [str(flight_log), "--airframe", "nope", *out]),
              ("plot", [str(flight_log), "--out", str(tmp_path / "bad.json")])]
    # in process (an uncaught exception would fail the test), then a few through the real CLI
    for command, args in cases:
        assert main([command, *args]) == 2, (command, args)
        captured = capsys.readouterr()
        _one_line_error(subprocess.CompletedProcess(args, 2, captured.out, captured.err), command)
    for command, args in cases[:1] + cases[4:5] + cases[-2:-1]:
        _one_line_error(sectorpilot(command, *args), command)
    assert "no SECTOR_STABILITY_STATUS" in sectorpilot("plot", no_sector).stderr
