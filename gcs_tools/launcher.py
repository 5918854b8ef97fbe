"""Start, watch and stop the two SITL processes (``python -m sim`` and ``python -m autopilot``).

Used by ``sectorpilot sitl`` and by the ``sitl`` test fixture. Ports follow PX4
SITL's multi-vehicle set-up (``mavkit.ports``): instance I's simulator on 4560 + I, the
vehicle sending to 14550 (the ground station, shared by every instance) from 18570 + I
and to 14540 + I (API clients) from 14580 + I. Any port can be given explicitly (0 =
let the system pick, for the local ones). ``count > 1`` starts a fleet: one
``python -m sim --count N`` and one ``python -m autopilot --count N`` host the N
vehicles' simulators and autopilots, instances I..I+N-1 (explicit ports are the first
vehicle's and go up by one per vehicle; the ground-station port is shared).
"""

from __future__ import annotations

import os
import queue
import re
import signal
import socket
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

from mavkit.geo import PX4_SITL_HOME, ned_to_geodetic
from mavkit.ports import check_fleet

DEFAULT_HOME = ",".join(map(str, PX4_SITL_HOME))
"""``--home`` of both processes by default: PX4 SITL's home, as ``LAT,LON,ALT``."""

READY_TIMEOUT_S = 120.0
"""A fresh checkout's first simulator start compiles its kernel (~10 s, more under load)."""


def free_udp_port() -> int:
    """A UDP port nobody holds right now on 127.0.0.1 (for tests: never the well-known ones)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def free_udp_port_range(count: int) -> int:
    """The first of ``count`` consecutive UDP ports nobody holds right now on 127.0.0.1 (a
    fleet's API ports in tests: the first vehicle's, +1 each)."""
    for _ in range(200):
        base = free_udp_port()
        if base + count > 65536:
            continue
        held = []
        try:
            for port in range(base, base + count):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                held.append(s)
                s.bind(("127.0.0.1", port))
            return base
        except OSError:
            continue
        finally:
            for s in held:
                s.close()
    raise RuntimeError(f"no {count} consecutive free UDP ports on 127.0.0.1")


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
    count: int = 1                                      # vehicles: instances instance..instance+count-1
    homes: list[str] | None = None                      # one LAT,LON,ALT per vehicle (default: home)
    per_process: int = 20                               # a fleet's vehicles per process pair (Fleet)
    record_per_instance: bool = False                   # name records STEM-iI even for one vehicle

    def vehicle_ports(self):
        """Each vehicle's ports (mavkit.ports.VehiclePorts); ValueError if two meet."""
        return check_fleet(self.instance, self.count, hil=self.hil_port, gcs_remote=self.gcs_port,
                           gcs_local=self.gcs_local_port, api_remote=self.api_port,
                           api_local=self.api_local_port)

    def vehicle_homes(self) -> list[str]:
        if self.homes is None:
            return [self.home] * self.count
        if len(self.homes) != self.count:
            raise ValueError(f"{len(self.homes)} homes for {self.count} vehicles")
        return list(self.homes)

    def vehicle_record(self, k: int) -> Path | None:
        """The simulator's CSV of vehicle k: ``record`` alone, else ``STEM-iI.SUFFIX``."""
        if self.record is None or (self.count == 1 and not self.record_per_instance):
            return self.record
        path = Path(self.record)
        return path.with_name(f"{path.stem}-i{self.instance + k}{path.suffix}")


def grid_homes(home: str, count: int, spacing_m: float) -> list[str]:
    """``count`` homes on a square grid north and east of ``home`` (``LAT,LON,ALT``),
    ``spacing_m`` apart, row by row (vehicle k at row k // n, column k % n, n = ceil(sqrt
    count)), as ``LAT,LON,ALT`` strings."""
    lat, lon, alt = (float(v) for v in home.split(","))
    columns = max(1, int(__import__("math").ceil(count ** 0.5)))
    homes = []
    for k in range(count):
        north, east = (k // columns) * spacing_m, (k % columns) * spacing_m
        la, lo, al = ned_to_geodetic(north, east, 0.0, (lat, lon, alt))
        homes.append(f"{la:.7f},{lo:.7f},{al:g}")
    return homes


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
        self._pump_thread = threading.Thread(target=self._pump, daemon=True)
        self._pump_thread.start()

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
        self._pump_thread.join(2.0)         # its last lines (the simulator's counters) read

    def drain(self) -> list[str]:
        """Every line not yet taken by :meth:`wait_for`."""
        lines = []
        while True:
            try:
                lines.append(self.lines.get_nowait())
            except queue.Empty:
                return lines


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


def _state(pid: int) -> str:
    """The process's state letter (Linux /proc: R, S, T stopped, ...); "" if unknown."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return ""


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
    """Both processes; ``start()`` returns when the vehicle's links are up.

    With ``options.count > 1`` the two processes host the whole fleet; ``start()``
    returns the first vehicle's endpoints and :attr:`fleet` holds every vehicle's.
    """

    def __init__(self, options: SitlOptions, echo: bool = False):
        self.options = options
        self.echo = echo
        self.sim: _Child | None = None
        self.autopilot: _Child | None = None
        self.endpoints: Endpoints | None = None
        self.fleet: list[Endpoints] = []

    def start(self) -> Endpoints:
        o = self.options
        ports = o.vehicle_ports()
        homes = o.vehicle_homes()
        fleet = o.count > 1
        sim_prefix, ap_prefix, placement_args = _placement(o)
        sim_argv = [*sim_prefix, sys.executable, "-m", "sim", *placement_args, "--airframe", o.airframe,
                    "--hil-port", str(ports[0].hil), "--speed", o.speed,
                    "--effects", o.effects, "--seed", str(o.seed),
                    "--state-message", o.state_message, "--sensors", o.sensors]
        sim_argv += [a for home in (homes if fleet else homes[:1]) for a in ("--home", home)]
        if fleet:
            sim_argv += ["--count", str(o.count)]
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
            sim_argv += [a for k in range(o.count) for a in ("--record", str(o.vehicle_record(k)))]
        sim_argv += [a for spec in o.fail for a in ("--fail", spec)]
        sim_argv += [a for value in o.sim_params for a in ("--param", value)]
        try:
            self.sim = _Child("simulator", sim_argv, self.echo)
            hil_ports = [int(self.sim.wait_for(r"sim: listening on udp [\d.]+:(\d+)", READY_TIMEOUT_S).group(1))
                         for _ in range(o.count)]
            first = ports[0]
            ap_argv = [*ap_prefix, sys.executable, "-m", "autopilot", *placement_args,
                       "--airframe", o.airframe, "--instance", str(o.instance),
                       "--gcs-port", str(first.gcs_remote), "--api-port", str(first.api_remote),
                       "--gcs-local-port", str(first.gcs_local), "--api-local-port", str(first.api_local)]
            ap_argv += [a for port in hil_ports for a in ("--hil", f"127.0.0.1:{port}")]
            ap_argv += [a for home in (homes if fleet else homes[:1]) for a in ("--home", home)]
            if fleet:
                ap_argv += ["--count", str(o.count)]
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
            self.fleet = [self._read_endpoints(port) for port in hil_ports]
            # ready means armable: the simulator's first sample has arrived (a fresh checkout's
            # first simulator start spends several seconds compiling its kernel) and, flying the
            # estimator, its estimate is aligned and aided (about 11 s of simulation time)
            for _ in hil_ports:
                self.autopilot.wait_for(r"autopilot: simulator data from", READY_TIMEOUT_S)
            if o.wait_for_estimate:
                for _ in hil_ports:
                    self.autopilot.wait_for(r"autopilot: ready to arm", READY_TIMEOUT_S)
            self.endpoints = self.fleet[0]
        except BaseException:
            self.stop()
            raise
        return self.endpoints

    def _read_endpoints(self, hil_port: int) -> Endpoints:
        """One vehicle's block of the autopilot's start-up lines."""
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
        self.resume()                       # a paused child would not see its SIGTERM
        for child in (self.autopilot, self.sim):
            if child is not None:
                child.stop()

    def pause(self) -> None:
        """Stop both processes (SIGSTOP) where they are, and return once both are stopped:
        lockstep time stands still and an idle vehicle costs no CPU (the pytest plugin's
        shared vehicles between their tests). :meth:`resume` lets them go on; the vehicle sees
        no time pass, only a wall-clock gap."""
        children = (self.autopilot, self.sim)
        self._signal(signal.SIGSTOP, children)
        deadline = time.monotonic() + 5.0
        for child in children:
            while (child is not None and child.proc.poll() is None and _state(child.proc.pid) not in "Tt"
                   and time.monotonic() < deadline):
                time.sleep(0.001)

    def resume(self) -> None:
        """SIGCONT, the simulator first: its next datagram is on the way when the autopilot
        looks, so the autopilot's sensor timeout (wall clock) rarely sees the gap."""
        self._signal(signal.SIGCONT, (self.sim, self.autopilot))

    @staticmethod
    def _signal(signum: int, children) -> None:
        for child in children:
            if child is not None and child.proc.poll() is None:
                try:
                    child.proc.send_signal(signum)
                except ProcessLookupError:
                    pass

    def __enter__(self) -> Endpoints:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


class Fleet:
    """A fleet of ``options.count`` vehicles in pairs of processes of at most
    ``options.per_process`` vehicles each (one :class:`Sitl` of ``count`` M per pair:
    ``python -m sim --count M``, ``python -m autopilot --count M``).

    One pair is cheapest in memory (the libraries are loaded once) and, with the
    vehicles' steps due together, in CPU (one wake-up per control period for all); more
    pairs put more cores to work (docs/sitl.md, Fleet, has both measured). Explicit
    ports are the first vehicle's, as for one pair.
    """

    def __init__(self, options: SitlOptions, echo: bool = False):
        self.options = options
        self.echo = echo
        per = max(1, options.per_process)
        homes = options.vehicle_homes()
        self.pairs: list[Sitl] = []
        for first in range(0, options.count, per):
            count = min(per, options.count - first)
            shift = lambda port: port + first if port else port  # noqa: E731 (None, 0 stay)
            self.pairs.append(Sitl(replace(
                options, instance=options.instance + first, count=count, homes=homes[first:first + count],
                hil_port=shift(options.hil_port), gcs_local_port=shift(options.gcs_local_port),
                api_port=shift(options.api_port), api_local_port=shift(options.api_local_port),
                record_per_instance=options.count > 1), echo))
        self.fleet: list[Endpoints] = []
        self.endpoints: Endpoints | None = None

    def start(self) -> Endpoints:
        self.options.vehicle_ports()            # the whole fleet's ports, checked at once
        try:
            for pair in self.pairs:
                pair.start()
                self.fleet += pair.fleet
        except BaseException:
            self.stop()
            raise
        self.endpoints = self.fleet[0]
        return self.endpoints

    def processes(self) -> list[_Child]:
        return [child for pair in self.pairs for child in (pair.sim, pair.autopilot) if child is not None]

    def poll(self) -> str | None:
        for pair in self.pairs:
            died = pair.poll()
            if died:
                return died
        return None

    def stop(self) -> None:
        for pair in self.pairs:
            pair.stop()

    def __enter__(self) -> Endpoints:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()
