"""Faults: either process killed and restarted; the other keeps running, the vehicle disarmed."""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import numpy as np
import pytest
from pymavlink import mavutil

from gcs_tools.launcher import _Child

from ..processes import cpu_s
from .conftest import free_udp_port, recv
from .test_lockstep import CLIENT_SPEED, arm, connect, fly_to, offboard


BUSY_POLL = ("--busy-poll-us", "1000")
WAITS = pytest.mark.parametrize("wait", [(), BUSY_POLL], ids=["blocking", "busy-poll"])


def start_sim(port: int, wait=()) -> _Child:
    child = _Child("simulator", [sys.executable, "-m", "sim", "--airframe", "hummingbird", "--hil-port",
                                 str(port), "--speed", CLIENT_SPEED, *wait], echo=False)
    child.wait_for(r"sim: listening on udp", 60)
    return child


def start_autopilot(hil_port: int, gcs_port: int, wait=()) -> _Child:
    child = _Child("autopilot", [sys.executable, "-m", "autopilot", "--airframe", "hummingbird", "--hil",
                                 f"127.0.0.1:{hil_port}", "--gcs-port", str(gcs_port), "--api-port",
                                 str(free_udp_port()), "--gcs-local-port", "0", "--api-local-port", "0",
                                 # process life cycle, not estimation: armable at the first sample
                                 "--state-source", "ground-truth", *wait], echo=False)
    child.wait_for(r"autopilot: link api", 60)
    return child


def cpu_used_s(child: _Child, seconds: float) -> float:
    """CPU seconds ``child`` uses over the next ``seconds`` of wall time."""
    before = cpu_s(child.proc.pid)
    time.sleep(seconds)
    return cpu_s(child.proc.pid) - before


@pytest.fixture
def children():
    started: list[_Child] = []
    yield started
    for child in started:
        child.stop()


def heartbeat_armed(conn) -> bool:
    hb = recv(conn, "HEARTBEAT", condition=lambda m: m.get_srcComponent() == 1)
    return bool(hb.base_mode & mavutil.mavlink.MAV_MODE_FLAG_SAFETY_ARMED)


def no_traceback(child: _Child) -> bool:
    return not any("Traceback" in line for line in child.tail)


@WAITS
def test_killing_and_restarting_either_process_leaves_both_running_and_the_vehicle_disarmed(children, wait):
    hil_port, gcs_port = free_udp_port(), free_udp_port()
    sim = start_sim(hil_port, wait)
    autopilot = start_autopilot(hil_port, gcs_port, wait)
    children += [sim, autopilot]
    conn = connect(gcs_port)
    arm(conn)
    offboard(conn)
    fly_to(conn, np.array([0.0, 0.0, -1.0]))

    # the simulator dies: the autopilot reports its sensors unhealthy and refuses to arm
    sim.proc.kill()
    sim.proc.wait()
    recv(conn, "STATUSTEXT", timeout_s=10, condition=lambda m: "sensors unhealthy" in m.text)
    status = recv(conn, "SYS_STATUS", timeout_s=10)
    assert status.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK == 0
    assert cpu_used_s(autopilot, 1.0) < 0.2                # waiting, not spinning

    # it comes back on the same port: time went backwards, the autopilot resets disarmed
    sim = start_sim(hil_port, wait)
    children.append(sim)
    recv(conn, "STATUSTEXT", timeout_s=20, condition=lambda m: "restarted" in m.text)
    assert not heartbeat_armed(conn)
    assert autopilot.proc.poll() is None and no_traceback(autopilot)
    arm(conn)                                            # healthy again

    # the autopilot dies and comes back: the simulator follows the new address
    autopilot.proc.send_signal(signal.SIGKILL)
    autopilot.proc.wait()
    assert cpu_used_s(sim, 1.0) < 0.2                      # waiting, not spinning
    autopilot = start_autopilot(hil_port, gcs_port, wait)
    children.append(autopilot)
    conn = connect(gcs_port)
    assert not heartbeat_armed(conn)
    status = recv(conn, "SYS_STATUS", timeout_s=20,
                  condition=lambda m: m.onboard_control_sensors_health & mavutil.mavlink.MAV_SYS_STATUS_PREARM_CHECK)
    assert sim.proc.poll() is None and no_traceback(sim)
    assert autopilot.proc.poll() is None and no_traceback(autopilot)


def test_sigterm_stops_both_processes_of_the_launcher_cleanly(tmp_path):
    gcs, api = free_udp_port(), free_udp_port()
    proc = subprocess.Popen([sys.executable, "-m", "gcs_tools", "sitl", "--speed", "max", "--hil-port", "0",
                             "--gcs-port", str(gcs), "--api-port", str(api), "--gcs-local-port", "0",
                             "--api-local-port", "0", "--log-dir", str(tmp_path), "--pin-cpu", "none"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        lines = []
        deadline = time.monotonic() + 60
        while time.monotonic() < deadline:
            line = proc.stdout.readline()
            lines.append(line)
            if "is up" in line:
                break
        assert any("is up" in line for line in lines), lines
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
        assert proc.returncode == 0
        assert "Traceback" not in out
    finally:
        if proc.poll() is None:
            proc.kill()
    # no child left behind
    leftover = subprocess.run(["pgrep", "-f", f"--gcs-port {gcs}"], capture_output=True, text=True)
    assert leftover.stdout.strip() == ""
