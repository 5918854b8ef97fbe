"""Where the launcher puts the two processes at --speed max, and how they wait."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from .conftest import recv
from .test_lockstep import connect


def cores(pid: int) -> str:
    status = Path(f"/proc/{pid}/status").read_text()
    return next(line.split()[1] for line in status.splitlines() if line.startswith("Cpus_allowed_list"))


def argv(pid: int) -> list[str]:
    return Path(f"/proc/{pid}/cmdline").read_bytes().decode().split("\0")


def flies(ep) -> bool:
    """Lockstep runs: the vehicle's ATTITUDE time (simulation time) moves on."""
    conn = connect(ep.gcs_remote[1])
    try:
        first = recv(conn, "ATTITUDE").time_boot_ms
        return recv(conn, "ATTITUDE", condition=lambda m: m.time_boot_ms > first + 1000) is not None
    finally:
        conn.close()


TWO_CORES = sorted(os.sched_getaffinity(0))[:2]


@pytest.mark.skipif(len(TWO_CORES) < 2, reason="needs two cores")
@pytest.mark.parametrize("pin", ["auto", "given"])
def test_speed_max_on_two_cores_gives_each_process_a_core_and_busy_polling(start_sitl, pin):
    a, b = TWO_CORES
    sitl, ep = start_sitl(airframe="hummingbird", pin_cpu="auto" if pin == "auto" else f"{a},{b}")
    sim, autopilot = sitl.sim.proc.pid, sitl.autopilot.proc.pid
    assert cores(sim) != cores(autopilot)
    assert all(cores(pid).isdigit() for pid in (sim, autopilot))
    if pin == "given":
        assert (cores(sim), cores(autopilot)) == (str(a), str(b))
    assert "--busy-poll-us" in argv(sim) and "--busy-poll-us" in argv(autopilot)
    assert flies(ep)


def test_pin_cpu_n_puts_both_processes_on_core_n_blocking(start_sitl):
    core = str(min(os.sched_getaffinity(0)))
    sitl, ep = start_sitl(airframe="hummingbird", pin_cpu=core)
    sim, autopilot = sitl.sim.proc.pid, sitl.autopilot.proc.pid
    assert cores(sim) == cores(autopilot) == core
    assert "--busy-poll-us" not in argv(sim) + argv(autopilot)
    assert flies(ep)


@pytest.mark.parametrize("args", [
    ("--pin-cpu", "4096"),
    ("--pin-cpu", "a,b"),
    ("--pin-cpu", "0,0,0"),
    ("--pin-cpu", f"{min(os.sched_getaffinity(0))},{min(os.sched_getaffinity(0))}"),
    ("--speed", "-1"),
    ("--instance", "500"),
])
def test_bad_sitl_arguments_exit_2_with_one_line(args):
    proc = subprocess.run([sys.executable, "-m", "gcs_tools", "sitl", *args], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 2, proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and args[0] in proc.stderr, proc.stderr
