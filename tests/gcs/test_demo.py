"""`python -m gcs_tools.demo` (what `make demo` runs), with a short flight to keep the test quick."""

from __future__ import annotations

import subprocess
import sys


def test_demo_flies_logs_and_summarises(tmp_path):
    (tmp_path / "short.csv").write_text("t,north,east,down,yaw\n0,0,0,-1,0\n4,1,0,-1,30\n10,1,0,-1,30\n")
    proc = subprocess.run([sys.executable, "-m", "gcs_tools.demo", "--flight", str(tmp_path / "short.csv"),
                           "--out", str(tmp_path / "demo")], capture_output=True, text=True, timeout=180)
    print(proc.stdout, proc.stderr)
    assert proc.returncode == 0, proc.stderr
    out = proc.stdout
    assert "Table II" in out and "demo: done" in out
    for loop in ("angular momentum (k_yw)", "attitude (k_eta)", "inertial velocity (k_vI)", "position (k_zeta)"):
        line = next(ln for ln in out.splitlines() if ln.startswith(loop))
        assert "satisfied" in line or "violated" in line, line
    logs = list((tmp_path / "demo" / "logs").glob("*.tlog"))
    assert len(logs) == 1 and logs[0].stat().st_size > 10_000
    assert "landed at" in proc.stderr and "now Hold" in proc.stderr


def test_demo_bad_flight_exit_2(tmp_path):
    (tmp_path / "bad.csv").write_text("t,north\n0,0\n")
    proc = subprocess.run([sys.executable, "-m", "gcs_tools.demo", "--flight", str(tmp_path / "bad.csv"),
                           "--out", str(tmp_path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
