"""`sectorpilot verify` as a user runs it: the installed console script."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))


def sectorpilot(*args, cwd=None, timeout=300):
    return subprocess.run([SECTORPILOT, *args], capture_output=True, text=True, cwd=cwd,
                          timeout=timeout, env={**os.environ, "MPLBACKEND": "Agg"})


@pytest.fixture(scope="module")
def paper_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("verify")
    proc = sectorpilot("verify", "--airframe", "starmac", "--flight", "paper",
                       "--json", "out.json", "--plots", "plots", cwd=out)
    return proc, out


def test_verify_prints_table_ii_tracking_and_timing(paper_run):
    proc, _ = paper_run
    assert proc.returncode == 0, proc.stderr
    for text in ("angular momentum (k_yw)", "attitude (k_eta)", "inertial velocity (k_vI)",
                 "position (k_zeta)", "a paper", "margin", "tracking error", "x real time"):
        assert text in proc.stdout


def test_verify_json_has_the_documented_shape(paper_run):
    proc, out = paper_run
    doc = json.loads((out / "out.json").read_text())
    assert doc["airframe"] == "STARMAC" and doc["flight"] == "paper" and doc["effects"] == []
    assert doc["stable"] is True
    assert doc["sim_time_s"] == pytest.approx(201.0, abs=0.02)
    assert doc["wall_time_s"] > 0
    assert set(doc["loops"]) == {"angular_momentum", "attitude", "velocity", "position"}
    for name, k in (("angular_momentum", 10.4), ("attitude", 0.314), ("velocity", 1.0), ("position", 1.5)):
        loop = doc["loops"][name]
        assert loop["k"] == pytest.approx(k)
        assert loop["status"] == "satisfied"
        assert isinstance(loop["a"], float) and loop["a_paper"] < 0
        if loop["a"] < 0:
            assert loop["bound"] == pytest.approx(-1 / loop["a"])
        assert loop["margin"] == pytest.approx(-k * loop["a"])
    assert set(doc["tracking"]) == {"rms_m", "max_m", "final_m"}
    assert 0 < doc["tracking"]["rms_m"] <= doc["tracking"]["max_m"]
    # the printed table carries the same numbers
    assert f"{doc['loops']['position']['a']:.4g}" in proc.stdout


def test_verify_writes_the_figures(paper_run):
    _, out = paper_run
    for name in ("setpoints.png", "tracking_error.png", "sector.png"):
        png = (out / "plots" / name).read_bytes()
        assert png.startswith(b"\x89PNG") and len(png) > 20_000


STARMAC_TOML = (Path(__file__).resolve().parents[2] / "airframes" / "starmac.toml").read_text()


@pytest.mark.parametrize("option,content,message", [
    ("--airframe", STARMAC_TOML.replace("m_kg = 1.8263", "m_kg = -2"), "physical.m_kg: must be positive"),
    ("--flight", "t,north,east,yaw\n0,0,0,0\n", "missing column(s) down"),
    ("--flight", "t,north,east,down,yaw\n0,0,0,-1,0\n1,zero,0,-1,0\n", "line 3: north is not a number"),
    ("--flight", "t,north,east,down,yaw\n0,0,0,-1,0\n2,0,0,-1,0\n1,0,0,-1,0\n", "line 4: times must increase"),
    ("--effects", None, "unknown effect"),
])
def test_bad_input_is_refused_with_a_clear_message_and_status_2(tmp_path, option, content, message):
    if content is None:
        value = "flapping,turbulence"
    else:
        value = str(tmp_path / ("mine.toml" if option == "--airframe" else "flight.csv"))
        Path(value).write_text(content)
    proc = sectorpilot("verify", option, value)
    assert proc.returncode == 2
    assert message in proc.stderr
    assert "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


def test_a_csv_flight_is_flown(tmp_path):
    csv = tmp_path / "flight.csv"
    csv.write_text("t,north,east,down,yaw\n0,0,0,-1,0\n1,1,0,-1,90\n15,1,0,-1,90\n")
    proc = sectorpilot("verify", "--airframe", "hummingbird", "--flight", str(csv), "--json",
                       str(tmp_path / "r.json"))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["flight"] == "flight" and doc["sim_time_s"] == pytest.approx(15.0, abs=0.02)
    assert doc["tracking"]["final_m"] < 0.05


def test_verify_with_the_estimator_reports_the_estimation_error(tmp_path):
    """--state-source estimator: alignment on the ground, take-off, then the flight on the
    estimate; the JSON and the table carry the estimation error per state."""
    csv = tmp_path / "flight.csv"
    csv.write_text("t,north,east,down,yaw\n0,0,0,-1,0\n1,1,0,-1,0\n15,1,0,-1,0\n")
    proc = sectorpilot("verify", "--airframe", "hummingbird", "--flight", str(csv),
                       "--state-source", "estimator", "--seed", "3", "--json", str(tmp_path / "r.json"),
                       "--plots", str(tmp_path / "plots"))
    assert proc.returncode == 0, proc.stderr
    doc = json.loads((tmp_path / "r.json").read_text())
    assert doc["state_source"] == "estimator" and doc["stable"] is True
    assert doc["sim_time_s"] == pytest.approx(15.0, abs=0.02)
    e = doc["estimation"]
    assert 10.0 < e["align_s"] < 11.0 and e["takeoff_s"] == pytest.approx(10.0)
    for key in ("position_ned_m", "velocity_ned_m_s", "euler_rad"):
        assert len(e[key]["rms"]) == len(e[key]["max"]) == 3
        assert all(0 < r <= m for r, m in zip(e[key]["rms"], e[key]["max"]))
    assert 0 < e["position_m"]["rms"] < 2.0 and 0 < e["velocity_m_s"]["max"] < 0.3
    assert max(map(abs, e["gyro_bias_error_rad_s"])) < 2e-3
    for text in ("state source: estimator", "estimation error", "position N, E, D", "roll, pitch, yaw",
                 "final bias error", "alignment on the ground"):
        assert text in proc.stdout
    assert f"{e['position_ned_m']['max'][0]:.3f}" in proc.stdout
    png = (tmp_path / "plots" / "estimation.png").read_bytes()      # estimate vs truth
    assert png.startswith(b"\x89PNG") and len(png) > 20_000


def test_ground_truth_is_the_default_state_source(paper_run):
    _, out = paper_run
    doc = json.loads((out / "out.json").read_text())
    assert doc["state_source"] == "ground-truth" and doc["estimation"] is None


@pytest.mark.parametrize("args,message", [
    (("--state-source", "ekf"), "--state-source 'ekf': must be one of ground-truth, estimator"),
    (("--state-source", "estimator", "--effects", "noise,delay"),
     "effects delay, noise act on the measured state"),
    (("--param", "EKF2_HGT_REF=7"), "--param EKF2_HGT_REF=7: EKF2_HGT_REF: 7 is outside [0, 1]"),
    (("--param", "NO_SUCH=1"), "unknown parameter 'NO_SUCH'"),
    (("--param", "EKF2_HGT_REF"), "expected NAME=VALUE"),
    (("--param", "EKF2_HGT_REF=x"), "expected a number, got 'x'"),
])
def test_bad_state_source_options_exit_2_with_one_line(args, message):
    proc = sectorpilot("verify", *args)
    assert proc.returncode == 2
    assert message in proc.stderr and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1
