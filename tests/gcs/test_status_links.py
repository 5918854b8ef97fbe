"""`sectorpilot sitl` with a signing key and the links open to other machines, as a user runs
it: the start-up lines say each link's policy and warn about the one that is reachable
without requiring signing; `sectorpilot status` shows each link's counters, so frames
rejected on the GCS link are visible."""

from __future__ import annotations

import json
import signal
import socket
import subprocess
import sys
import time

from pymavlink.dialects.v20 import common as C

from autopilot.mavlink.signing import write_key
from gcs_tools.launcher import free_udp_port

from .ground import sectorpilot


def test_sitl_shows_the_policies_warns_about_exposure_and_status_counts_rejections(tmp_path):
    key = tmp_path / "vehicle.key"
    write_key(key, bytes(range(32)))
    gcs, api = free_udp_port(), free_udp_port()
    proc = subprocess.Popen([sys.executable, "-m", "gcs_tools", "sitl", "--speed", "5", "--hil-port", "0",
                             "--gcs-port", str(gcs), "--api-port", str(api), "--gcs-local-port", "0",
                             "--api-local-port", "0", "--log-dir", str(tmp_path), "--bind", "0.0.0.0",
                             "--signing-key", str(key)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    raw = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        lines = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any("is up" in line for line in lines):
            lines.append(proc.stdout.readline())
        out = "".join(lines)
        assert "is up" in out, out
        links = {line.split()[2]: line for line in lines if line.startswith("autopilot: link ")}
        assert links["gcs"].rstrip().endswith("signing require") and "0.0.0.0:" in links["gcs"]
        assert links["api"].rstrip().endswith("signing accept")
        warnings = [line for line in lines if "WARNING" in line]
        assert len(warnings) == 1 and "link api is reachable from other machines" in warnings[0], warnings

        gcs_local = int(links["gcs"].split("local ")[1].split()[0].rsplit(":", 1)[1])
        packer = C.MAVLink(None, srcSystem=250, srcComponent=190)
        for _ in range(3):                                  # unsigned: dropped and counted
            raw.sendto(C.MAVLink_command_long_message(1, 1, 400, 0, 1, 0, 0, 0, 0, 0, 0).pack(packer),
                       ("127.0.0.1", gcs_local))
        time.sleep(0.5)
        p = sectorpilot("status", "--json", "--connect", f"udpin://0.0.0.0:{api}")
        assert p.returncode == 0, p.stderr
        s = json.loads(p.stdout)
        assert s["armed"] is False
        assert s["links"]["gcs"]["policy"] == "require" and s["links"]["gcs"]["unsigned_dropped"] == 3
        assert s["links"]["gcs"]["exposed"] and s["links"]["gcs"]["signing_outgoing"]
        assert s["links"]["api"]["policy"] == "accept" and s["links"]["api"]["unsigned_accepted"] > 0
        human = sectorpilot("status", "--connect", f"udpin://0.0.0.0:{api}").stdout
        assert "links" in human and "require" in human and "reachable from other machines" in human
    finally:
        raw.close()
        proc.send_signal(signal.SIGTERM)
        try:
            proc.communicate(timeout=20)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 0
