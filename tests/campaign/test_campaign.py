"""A small campaign on a local Dask cluster: the same table on 1 and 2 workers, each row the
flight run_verification flies for the row's parameters, a summary that counts the table,
and its report."""

import json
import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from airframes import load_airframe
from autopilot.core import Status, corollary1
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from verification.campaign.run import read_table
from verification.run import run_verification
from verification.schema import LOOP_NAMES

from .specs import write

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))
TOL = 1e-9          # as tests/verification/test_batch.py


def sectorpilot(*args, cwd):
    return subprocess.run([SECTORPILOT, *args], capture_output=True, text=True, cwd=cwd, timeout=600,
                          env={**os.environ, "MPLBACKEND": "Agg"})


@pytest.fixture(scope="module")
def campaigns(tmp_path_factory):
    """The same spec flown on 1 worker (batches of 5) and on 2 (batches of 3): two Dask local
    clusters started and stopped. Alone it takes about 15 s; in the parallel suite it runs in the niced CPU group (docs/testing.md), which takes what the SITL tests leave of the two cores, so its wall time there can pass 30 s."""
    root = tmp_path_factory.mktemp("campaign")
    spec = write(root)
    one = sectorpilot("campaign", str(spec), "--workers", "1", "--out", "one", cwd=root)
    two = sectorpilot("campaign", str(spec), "--workers", "2", "--batch", "3", "--out", "two", cwd=root)
    return root, one, two


def test_the_campaign_runs_and_shows_its_progress(campaigns):
    root, one, two = campaigns
    for proc in (one, two):
        assert proc.returncode == 0, proc.stderr
        assert "campaign: 16/16 flights (100.0 %)" in proc.stderr
        assert "position (k_zeta)" in proc.stdout and "wrote" in proc.stdout
    assert len(list((root / "one" / "flights").glob("part-*.parquet"))) == 4       # 16 / 5
    assert len(list((root / "two" / "flights").glob("part-*.parquet"))) == 6       # 16 / 3


def test_one_and_two_workers_give_the_same_table(campaigns):
    root, _, _ = campaigns
    one, two = read_table(root / "one"), read_table(root / "two")
    assert one.num_rows == 16
    assert one.equals(two)
    assert one.column("index").to_pylist() == list(range(16))


def test_the_draws_are_per_sample_the_same_at_each_grid_point(campaigns):
    rows = read_table(campaigns[0] / "one").to_pylist()
    nominal = load_airframe("hummingbird").physical
    assert [r["k_zeta"] for r in rows] == [1.2] * 8 + [2.4] * 8
    for a, b in zip(rows[:8], rows[8:]):
        assert (a["m_kg"], a["tau_s"], a["seed"]) == (b["m_kg"], b["tau_s"], b["seed"])
    assert len({r["m_kg"] for r in rows}) == 8
    assert all(0.8 * nominal.m_kg <= r["m_kg"] <= 1.2 * nominal.m_kg for r in rows)
    assert all(0.02 <= r["Kt_m"] <= 0.03 and 0.6 <= r["k_vI"] <= 1.6 for r in rows)


def close(a, b):
    if a is None or b is None:
        return a is b
    return math.isclose(a, b, rel_tol=TOL, abs_tol=0.0)


def test_each_row_is_the_flight_run_verification_flies(campaigns):
    """The row's parameters applied by hand: gains to the controller, the rest to the plant."""
    root = campaigns[0]
    hummingbird = load_airframe("hummingbird")
    flight = load_flight(root / "steps.csv")
    for row in read_table(root / "two").to_pylist():
        params = ParamStore(hummingbird)
        params.set("POS_K_ZETA", row["k_zeta"])
        params.set("POS_K_VI", row["k_vI"])
        p = hummingbird.physical
        plant = replace(hummingbird, physical=replace(
            p, m_kg=row["m_kg"], tau_s=row["tau_s"], Kt_m=row["Kt_m"],
            I_b_kg_m2=tuple(i * row["I_b_kg_m2"] for i in p.I_b_kg_m2)))
        r = run_verification(hummingbird, flight, seed=row["seed"], params=params, plant=plant, report_every=1)
        assert (row["stable"], row["diverged"], row["sim_time_s"]) == (r.stable, not r.stable, r.sim_time_s)
        for key, value in r.tracking().items():
            assert close(row[f"tracking_{key}"], value), (row["index"], key)
        for report in r.reports:
            loop = LOOP_NAMES[report.loop]
            assert row[f"{loop}_k"] == report.k and row[f"{loop}_status"] == report.status.key
            for name in ("a", "margin", "a_windowed", "input_energy"):
                assert close(row[f"{loop}_{name}"], getattr(report, name)), (row["index"], loop, name)
            assert row[f"{loop}_status_windowed"] == corollary1(report.k, report.a_windowed).key
            first = next((t for t, reports in zip(r.trace.report_t_s, r.trace.reports)
                          if reports[report.loop].status is Status.VIOLATED), None)
            assert row[f"{loop}_t_first_violation_s"] == first, (row["index"], loop)


def test_the_summary_counts_the_table(campaigns):
    root = campaigns[0]
    summary = json.loads((root / "one" / "summary.json").read_text())
    rows = read_table(root / "one").to_pylist()
    assert summary["n_flights"] == 16 and summary["diverged"] == sum(r["diverged"] for r in rows)
    for loop in LOOP_NAMES:
        s = summary["loops"][loop]
        assert s["satisfied"] == sum(r[f"{loop}_status"] == "satisfied" for r in rows)
        assert s["violated_yet_stable"] == sum(r[f"{loop}_status"] == "violated" and r["stable"] for r in rows)
        assert s["satisfied"] + s["violated"] + s["insufficient_excitation"] == 16
    assert summary["vehicle_seconds"] == pytest.approx(sum(r["sim_time_s"] for r in rows))
    manifest = json.loads((root / "one" / "campaign.json").read_text())
    assert manifest["batches"] == 4 and manifest["runs"][0]["flights"] == 16
    assert pq.read_schema(root / "one" / "flights" / "part-00000.parquet").field("m_kg").type == "double"


def test_the_report_of_a_campaign(campaigns):
    """The report of the campaign (maps, summary): a `sectorpilot report` process that draws
    with matplotlib. Alone it takes about 8 s; in the parallel suite it runs in the niced CPU group (docs/testing.md), which takes what the SITL tests leave of the two cores, so its wall time there can pass 30 s."""
    root = campaigns[0]
    proc = sectorpilot("report", "one", "--out", "report", "--map", "k_zeta,m_kg", "--versus", "tau_s", cwd=root)
    assert proc.returncode == 0, proc.stderr
    out = root / "report"
    md = (out / "report.md").read_text()
    for text in ("Corollary 1 per loop", "violated yet stable", "position (k_zeta)", "m_kg (kg): uniform [-0.2, 0.2]",
                 "![stability_map](stability_map.png)", "tracking_vs_tau_s.png"):
        assert text in md
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") == 4
    from verification.campaign.figures import stability_maps
    table = read_table(root / "one")
    figure = stability_maps(out / "check.png", "t", table, "k_zeta", "m_kg", {"k_zeta": [1.2, 2.4]}, {})
    cells = figure.lines["position (k_zeta)/cells"][1]
    assert cells.size == 2 * 8 and (cells[cells == cells] <= 1).all()     # fractions, some cells empty


def test_report_options_are_checked(campaigns):
    root = campaigns[0]
    proc = sectorpilot("report", "one", "--map", "k_zeta,nosuch", cwd=root)
    assert proc.returncode == 2
    assert proc.stderr.strip() == ("sectorpilot report: error: --map: 'nosuch' is not a parameter of this "
                                   "campaign (k_zeta, m_kg, I_b_kg_m2, tau_s, Kt_m, k_vI)")
