"""Start, watch and stop the two SITL processes (``python -m sim`` and ``python -m autopilot``).

Used by ``sectorpilot sitl`` and by the ``sitl`` test fixture. Ports follow PX4
SITL: the simulator on 4560, the vehicle sending to 14550 (ground station) and
14540 (API clients) from 18570 and 14580; instance I adds I to each. Any port
can be given explicitly (0 = let the system pick, for the local ones).
"""

from __future__ import annotations

import os
import queue
import re
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

from mavkit.geo import PX4_SITL_HOME

DEFAULT_HOME = ",".join(map(str, PX4_SITL_HOME))
"""``--home`` of both processes by default: PX4 SITL's home, as ``LAT,LON,ALT``."""

READY_TIMEOUT_S = 120.0
"""A fresh checkout's first simulator start compiles its kernel (~10 s, more under load)."""


def free_udp_port() -> int:
    """A UDP port nobody holds right now on 127.0.0.1 (for tests: never the well-known ones)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class LaunchError(RuntimeError):
    """A child did not start (its last output is in the message)."""


@dataclass
class SitlOptions:
    airframe: str = "starmac"
    speed: str = "1"
    instance: int = 0
    home: str = DEFAULT_HOME
    gcs: list[str] = field(default_factory=list)        # extra HOST:PORT targets
    log_dir: Path | None = Path("logs")
    effects: str = "none"
    seed: int = 0
    flight: str | None = None
    start_ned: str | None = None
    start_hovering: bool = False
    state_message: str = "odometry"
    state_source: str | None = None                     # estimator | ground-truth; None: estimator,
                                                        # ground-truth with a flight
    sensors: str = "realistic"                          # the simulator's --sensors
    wait_for_estimate: bool = True                      # start() returns once arming is possible
    record: Path | None = None
    hil_port: int | None = None
    gcs_port: int | None = None
    api_port: int | None = None
    gcs_local_port: int | None = None
    api_local_port: int | None = None
    pin_cpu: str = "auto"                               # auto | none | N | A,B
    fail: list[str] = field(default_factory=list)       # the simulator's --fail specs
    sim_params: list[str] = field(default_factory=list)  # the simulator's --param NAME=VALUE
    bind: str | None = None                             # local address of the links (autopilot --bind)
    signing_key: Path | None = None                     # docs/security.md
    gcs_signing: str | None = None                      # require | accept | off (autopilot defaults)
    api_signing: str | None = None
    link_signing: str | None = None
    telemetry_clock: str = "auto"                       # sim | wall | auto (docs/sitl.md)

    def port(self, explicit: int | None, base: int) -> int:
        return base + self.instance if explicit is None else explicit


@dataclass
class Endpoints:
    hil_port: int
    gcs_local: tuple[str, int]
    gcs_remote: tuple[str, int]
    api_local: tuple[str, int]
    api_remote: tuple[str, int]
    extra: list[tuple[str, int]]
    tlog: Path | None
    sysid: int

    @property
    def api_url(self) -> str:
        """What MAVSDK connects to (it listens where the vehicle sends)."""
        return f"udpin://0.0.0.0:{self.api_remote[1]}"

    @property
    def gcs_url(self) -> str:
        """What pymavlink, MAVProxy and QGroundControl connect to."""
        return f"udpin:127.0.0.1:{self.gcs_remote[1]}"


class _Child:
    """A child process whose stdout lines are forwarded (and kept for start-up checks)."""

    def __init__(self, name: str, argv: list[str], echo: bool):
        self.name = name
        self.proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     stdin=subprocess.DEVNULL, text=True, bufsize=1)
        self.lines: queue.Queue[str] = queue.Queue()
        self.tail: list[str] = []
        self._echo = echo
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.proc.stdout:
            line = line.rstrip("\n")
            self.tail = (self.tail + [line])[-20:]
            self.lines.put(line)
            if self._echo:
                print(line, flush=True)

    def wait_for(self, pattern: str, timeout_s: float) -> re.Match:
        deadline = time.monotonic() + timeout_s
        regex = re.compile(pattern)
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0 or (self.proc.poll() is not None and self.lines.empty()):
                raise LaunchError(f"{self.name} did not start: " + (" | ".join(self.tail[-5:]) or "no output"))
            try:
                line = self.lines.get(timeout=min(remaining, 0.2))
            except queue.Empty:
                continue
            match = regex.search(line)
            if match:
                return match

    def stop(self, timeout_s: float = 5.0) -> None:
        if self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


BUSY_POLL_US = 1000
"""At --speed max on two cores, each process polls for its peer's datagram this long
before blocking (docs/sitl.md, Speed)."""


def _placement(options: SitlOptions) -> tuple[list[str], list[str], list[str]]:
    """(simulator prefix, autopilot prefix, extra arguments of both) for --pin-cpu.

    In lockstep the two processes alternate, and waking a blocked process on another
    core costs ~80-100 us. `auto` at --speed max: with two cores, one each, polling
    for the peer's datagram instead of blocking (so each keeps its cache and the
    autopilot's telemetry overlaps the physics); with one core, both on it, blocking.
    `N` pins both to core N, blocking; `A,B` the simulator to A and the autopilot to
    B, polling. Below --speed max `auto` leaves placement to the kernel."""
    choice = options.pin_cpu
    if choice == "none" or (choice == "auto" and options.speed != "max") or not _has_taskset():
        return [], [], []
    if choice == "auto":
        cpus = sorted(os.sched_getaffinity(0))
        pair = (cpus[-1], cpus[-2]) if len(cpus) >= 2 else (cpus[-1],)
    else:
        pair = pinned_cores(choice)
    sim_core, ap_core = pair[0], pair[-1]
    busy = ["--busy-poll-us", str(BUSY_POLL_US)] if sim_core != ap_core else []
    return ["taskset", "-c", str(sim_core)], ["taskset", "-c", str(ap_core)], busy


def pinned_cores(choice: str) -> tuple[int, ...]:
    """The cores of ``--pin-cpu N`` or ``A,B`` (two different ones), each one this process
    may run on; ValueError naming the allowed cores otherwise."""
    allowed = os.sched_getaffinity(0)
    try:
        cores = tuple(int(c) for c in choice.split(","))
    except ValueError:
        cores = ()
    if not 1 <= len(cores) <= 2 or len(set(cores)) != len(cores) or not set(cores) <= allowed:
        raise ValueError(f"--pin-cpu must be auto, none, N or A,B (two different cores) from "
                         f"{sorted(allowed)}, got {choice!r}")
    return cores


def _security_args(o: SitlOptions) -> list[str]:
    """The autopilot's --bind, --signing-key and --*-signing of the options."""
    argv = ["--bind", o.bind] if o.bind else []
    if o.signing_key:
        argv += ["--signing-key", str(o.signing_key)]
    for link in ("gcs", "api", "link"):
        policy = getattr(o, f"{link}_signing")
        if policy:
            argv += [f"--{link}-signing", policy]
    return argv


def _has_taskset() -> bool:
    from shutil import which
    return which("taskset") is not None


class Sitl:
    """Both processes; ``start()`` returns when the vehicle's links are up."""

    def __init__(self, options: SitlOptions, echo: bool = False):
        self.options = options
        self.echo = echo
        self.sim: _Child | None = None
        self.autopilot: _Child | None = None
        self.endpoints: Endpoints | None = None

    def start(self) -> Endpoints:
        o = self.options
        sim_prefix, ap_prefix, placement_args = _placement(o)
        sim_argv = [*sim_prefix, sys.executable, "-m", "sim", *placement_args, "--airframe", o.airframe,
                    "--hil-port", str(o.port(o.hil_port, 4560)), "--speed", o.speed,
                    "--effects", o.effects, "--seed", str(o.seed), "--home", o.home,
                    "--state-message", o.state_message, "--sensors", o.sensors]
        start_ned, hovering = o.start_ned, o.start_hovering
        if o.flight:
            from autopilot.flights import load_flight
            flight = load_flight(o.flight)
            start_ned = start_ned or ",".join(repr(v) for v in flight.start_ned_m)
            hovering = True
            sim_argv += ["--start-yaw", repr(float(__import__("math").degrees(flight.start_yaw_rad)))]
        if start_ned:
            sim_argv += ["--start-ned", start_ned]
        if hovering:
            sim_argv.append("--start-hovering")
        if o.record:
            sim_argv += ["--record", str(o.record)]
        sim_argv += [a for spec in o.fail for a in ("--fail", spec)]
        sim_argv += [a for value in o.sim_params for a in ("--param", value)]
        try:
            self.sim = _Child("simulator", sim_argv, self.echo)
            hil_port = int(self.sim.wait_for(r"sim: listening on udp [\d.]+:(\d+)", READY_TIMEOUT_S).group(1))
            ap_argv = [*ap_prefix, sys.executable, "-m", "autopilot", *placement_args,
                       "--airframe", o.airframe,
                       "--instance", str(o.instance), "--hil", f"127.0.0.1:{hil_port}", "--home", o.home,
                       "--gcs-port", str(o.port(o.gcs_port, 14550)),
                       "--api-port", str(o.port(o.api_port, 14540)),
                       "--gcs-local-port", str(o.port(o.gcs_local_port, 18570)),
                       "--api-local-port", str(o.port(o.api_local_port, 14580))]
            ap_argv += [a for target in o.gcs for a in ("--link", target)]
            if o.log_dir:
                ap_argv += ["--log-dir", str(o.log_dir)]
            if o.flight:
                ap_argv += ["--flight", o.flight]
            if o.state_source:
                ap_argv += ["--state-source", o.state_source]
            ap_argv += _security_args(o)
            ap_argv += ["--telemetry-clock", o.telemetry_clock]
            # the autopilot's table holds the SIM_* values it pushes at the first sample
            ap_argv += [a for value in o.sim_params for a in ("--param", value)]
            self.autopilot = _Child("autopilot", ap_argv, self.echo)
            self.endpoints = self._read_endpoints(hil_port)
        except BaseException:
            self.stop()
            raise
        return self.endpoints

    def _read_endpoints(self, hil_port: int) -> Endpoints:
        ap = self.autopilot
        sysid = int(ap.wait_for(r"autopilot: .*, system (\d+),", READY_TIMEOUT_S).group(1))
        links = {}
        expected = 2 + len(self.options.gcs)
        while len(links) < expected:
            m = ap.wait_for(r"autopilot: link (\w+) local ([\d.]+):(\d+) remote ([\d.]+):(\d+)", READY_TIMEOUT_S)
            links[m.group(1)] = ((m.group(2), int(m.group(3))), (m.group(4), int(m.group(5))))
        tlog = None
        if self.options.log_dir:
            tlog = Path(ap.wait_for(r"autopilot: log (.+)$", READY_TIMEOUT_S).group(1))
        extra = [remote for name, (_, remote) in links.items() if name.startswith("extra")]
        # ready means armable: the simulator's first sample has arrived (a fresh checkout's
        # first simulator start spends several seconds compiling its kernel) and, flying the
        # estimator, its estimate is aligned and aided (about 11 s of simulation time)
        ap.wait_for(r"autopilot: simulator data from", READY_TIMEOUT_S)
        if self.options.wait_for_estimate:
            ap.wait_for(r"autopilot: ready to arm", READY_TIMEOUT_S)
        return Endpoints(hil_port=hil_port, gcs_local=links["gcs"][0], gcs_remote=links["gcs"][1],
                         api_local=links["api"][0], api_remote=links["api"][1], extra=extra,
                         tlog=tlog, sysid=sysid)

    def poll(self) -> str | None:
        """The name and status of a child that has exited, if any."""
        for child in (self.sim, self.autopilot):
            if child is not None and child.proc.poll() is not None:
                return f"the {child.name} exited with status {child.proc.returncode}"
        return None

    def stop(self) -> None:
        for child in (self.autopilot, self.sim):
            if child is not None:
                child.stop()

    def __enter__(self) -> Endpoints:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
