"""`sectorpilot report` on a .tlog holding the truth and the estimate: estimate vs truth.

The log is written with pymavlink (the autopilot's TlogWriter) from a real in-process
flight on the estimator (run_verification(..., state_source="estimator")): the truth as the
simulator sends it (HIL_STATE_QUATERNION: lat/lon degE7, alt mm, vx..vz cm/s NED,
attitude_quaternion), the estimate as the autopilot's ODOMETRY (frame LOCAL_NED, q, vx..vz
NED, estimator type AUTOPILOT) and LOCAL_POSITION_NED / ATTITUDE, with the setpoints and the
sector status. The report's estimation error must be the run's own, to the messages'
resolution (1 cm/s velocity, about 1 cm of latitude, float32 quaternions)."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from airframes import load_airframe
from autopilot.flights import load_flight
from autopilot.mavlink.dialect import use_dialect
from autopilot.mavlink.links import TlogWriter
from autopilot.mavlink.translate import sector_status_fields
from gcs_tools.flightlog import read_log
from mavkit.geo import PX4_SITL_HOME, ned_to_geodetic
from verification.run import ESTIMATOR, run_verification

SECTORPILOT = str(Path(sys.executable).with_name("sectorpilot"))
FLIGHT_CSV = "t,north,east,down,yaw\n0,0,0,-1,0\n2,1,0,-1,30\n8,1,1,-1.5,-30\n14,0,0,-1,0\n"
HOME = (PX4_SITL_HOME[0], PX4_SITL_HOME[1], PX4_SITL_HOME[2])
NAN9 = [float("nan")] * 21


def quaternion(euler_rad) -> list[float]:
    """[w, x, y, z] of 3-2-1 Euler angles (roll, pitch, yaw)."""
    roll, pitch, yaw = euler_rad
    x, y, z, w = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_quat()
    return [w, x, y, z]


def write_tlog(result, path: Path, truth: bool = True, odometry: bool = True,
               odometry_child_frame: int = 1) -> None:
    """The run's trajectories as the autopilot's .tlog would carry them (every control step)."""
    mavlink = use_dialect()
    mav = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    tr, est = result.trace, result.estimation
    log = TlogWriter(path)

    def put(t_s: float, msg) -> None:
        log.write(int(round(t_s * 1e6)), msg.pack(mav))
    put(0.0, mavlink.MAVLink_heartbeat_message(2, 12, 129, 0, 4, 3))
    put(0.0, mavlink.MAVLink_home_position_message(int(HOME[0] * 1e7), int(HOME[1] * 1e7), int(HOME[2] * 1e3),
                                                   0.0, 0.0, 0.0, [1, 0, 0, 0], 0, 0, 0))
    reports = dict(zip(tr.report_t_s, tr.reports))
    for i, t in enumerate(tr.t_s):
        ms, us = int(round(t * 1e3)), int(round(t * 1e6))
        p, v, e = tr.zeta_ned_m[i], est.v_I_ned_m_s[i], est.eta_rad[i]
        if truth:
            lat, lon, alt = ned_to_geodetic(*p, HOME)
            put(t, mavlink.MAVLink_hil_state_quaternion_message(
                us, quaternion(e), 0.0, 0.0, 0.0, int(round(lat * 1e7)), int(round(lon * 1e7)),
                int(round(alt * 1e3)), *(int(round(c * 100)) for c in v), 0, 0, 0, 0, -1000))
        ph, vh, eh = (np.asarray(a[i], float) for a in (est.zeta_hat_ned_m, est.v_hat_ned_m_s, est.eta_hat_rad))
        q = quaternion(eh)
        if odometry:
            vel = vh if odometry_child_frame == 1 else Rotation.from_quat(q[1:] + q[:1]).inv().apply(vh)
            put(t, mavlink.MAVLink_odometry_message(us, 1, odometry_child_frame, *ph, q, *vel, 0.0, 0.0, 0.0,
                                                    NAN9, NAN9, 0, 8, 100))
        put(t, mavlink.MAVLink_local_position_ned_message(ms, *ph, *vh))
        put(t, mavlink.MAVLink_attitude_message(ms, *eh, 0.0, 0.0, 0.0))
        put(t, mavlink.MAVLink_position_target_local_ned_message(ms, 1, 0, *tr.zeta_d_ned_m[i], 0, 0, 0, 0, 0, 0,
                                                                 tr.psi_d_rad[i], 0))
        for r in reports.get(t, ()):
            put(t, mavlink.MAVLink_sector_stability_status_message(time_boot_ms=ms, **sector_status_fields(r)))
    log.close()


@pytest.fixture(scope="module")
def flight(tmp_path_factory):
    work = tmp_path_factory.mktemp("estimation-log")
    csv = work / "flight.csv"
    csv.write_text(FLIGHT_CSV)
    result = run_verification(load_airframe("hummingbird"), load_flight(csv), seed=3, state_source=ESTIMATOR)
    assert result.stable
    return result, work


def sectorpilot(*args):
    return subprocess.run([SECTORPILOT, *map(str, args)], capture_output=True, text=True, timeout=300,
                          env={**os.environ, "MPLBACKEND": "Agg"})


def numbers(md: str, title: str) -> tuple[list[float], list[float]]:
    """RMS and max of one state's row in the report's estimation table."""
    row = next(line for line in md.splitlines() if line.startswith(f"| {title} |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    return [float(x) for x in cells[1].split(",")], [float(x) for x in cells[2].split(",")]


@pytest.mark.parametrize("child_frame", [1, 12], ids=["velocity-NED", "velocity-FRD"])
def test_the_report_gives_the_flights_estimation_error_and_plots_estimate_vs_truth(flight, tmp_path, child_frame):
    result, _ = flight
    tlog = tmp_path / "flight.tlog"
    write_tlog(result, tlog, odometry_child_frame=child_frame)
    expected = result.estimation_errors()
    log = read_log(tlog, progress=False)
    assert log.truth.source == "HIL_STATE_QUATERNION" and log.estimate.source == "ODOMETRY"
    got = log.estimation_error()
    assert got["samples"] == len(result.trace.t_s)
    for key, tol in (("position_ned_m", 0.012), ("velocity_ned_m_s", 0.006), ("euler_rad", 1e-4)):
        for stat in ("rms", "max"):
            assert got[key][stat] == pytest.approx(expected[key][stat], abs=tol), (key, stat)

    out = tmp_path / "report"
    proc = sectorpilot("report", tlog, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    md = (out / "report.md").read_text()
    assert "## Estimation error (estimate vs truth)" in md
    rms, peak = numbers(md, "position N, E, D")
    assert rms == pytest.approx(expected["position_ned_m"]["rms"], abs=0.013)
    assert peak == pytest.approx(expected["position_ned_m"]["max"], abs=0.013)
    rms, peak = numbers(md, "roll, pitch, yaw")                      # degrees
    assert rms == pytest.approx(np.degrees(expected["euler_rad"]["rms"]), abs=0.002)
    assert "ODOMETRY against HIL_STATE_QUATERNION" in md and "the log's HOME_POSITION" in md
    assert "](estimation.png)" in md
    png = (out / "estimation.png").read_bytes()
    assert png.startswith(b"\x89PNG") and len(png) > 20_000
    assert (out / "report.html").read_text().count("data:image/png;base64") == 4


def test_without_odometry_the_estimate_is_local_position_and_attitude(flight, tmp_path):
    result, _ = flight
    tlog = tmp_path / "flight.tlog"
    write_tlog(result, tlog, odometry=False)
    log = read_log(tlog, progress=False)
    assert log.estimate.source == "LOCAL_POSITION_NED + ATTITUDE"
    got, expected = log.estimation_error(), result.estimation_errors()
    assert got["position_ned_m"]["rms"] == pytest.approx(expected["position_ned_m"]["rms"], abs=0.012)
    assert got["euler_rad"]["max"] == pytest.approx(expected["euler_rad"]["max"], abs=1e-4)


def test_a_log_without_truth_says_so_in_one_line(flight, tmp_path):
    result, _ = flight
    tlog = tmp_path / "flight.tlog"
    write_tlog(result, tlog, truth=False)
    out = tmp_path / "report"
    proc = sectorpilot("report", tlog, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    md = (out / "report.md").read_text()
    section = md.split("## Estimation error (estimate vs truth)", 1)[1].strip().split("\n\n")[0]
    assert section == ("no ground truth in the log (no HIL_STATE_QUATERNION from the simulator): "
                       "no estimation error")
    assert not (out / "estimation.png").exists()
    assert "no ground truth in the log" in (out / "report.html").read_text()


def test_a_verify_json_with_the_estimator_reports_its_estimation_error(flight, tmp_path):
    result, work = flight
    from verification.schema import write_json
    write_json(result, tmp_path / "v.json")
    proc = sectorpilot("report", tmp_path / "v.json", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    md = (tmp_path / "r" / "report.md").read_text()
    rms, _ = numbers(md, "velocity N, E, D")
    assert rms == pytest.approx(result.estimation_errors()["velocity_ned_m_s"]["rms"], abs=6e-4)
    assert "state source: estimator" in md and "final bias error" in md
    assert re.search(r"alignment on the ground 10\.\d\d s", md)
