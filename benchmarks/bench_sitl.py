"""Two-process lockstep speed at --speed max (run by hand, not a test).

    .venv/bin/python benchmarks/bench_sitl.py [--repeat 3] [--effects all] [--pin-cpu auto|none|N|A,B]
                                              [--record] [--state-source ground-truth|estimator]
                                              [--clients none|pymavlink]
                                              [--telemetry-clock sim|wall|auto] [--tlog]
                                              [--airframe starmac|hummingbird]

With ``--state-source ground-truth`` (the default here) flies the `paper` flight (201 s)
through `python -m sim` and `python -m autopilot` over UDP for both airframes; with
``estimator`` (the simulator's realistic sensors, the autopilot on its estimate) the
scripted flight cannot start before the estimate is aligned, so the vehicle takes off
over MAVLink once it is ready (takeoff to 5 m, then Hold) and hovers instead: the
estimator, the control law and the monitor run every step either way. Both
ground-station links are received by this process (as QGroundControl and MAVSDK on the
same machine would); it prints simulated seconds per wall second (from the vehicle's
ATTITUDE time, over 190 s of simulation time from 5 s after the start or the
takeoff), the autopilot's resident memory (VmRSS) at the end, then
the per-step cost split measured in one process, on the code paths the two
processes run: physics (``Simulator.advance``), the simulator's MAVLink side
(``sim.measure()`` + ``HilEncoder.datagram`` + decoding the answer; with the estimator
also ``Sensors.sample`` and the truth), the autopilot's MAVLink side (``FrameDecoder`` on
the datagram, ODOMETRY to VehicleState, or with the estimator ``EstimatorSource.step``
on the HIL_SENSOR, ``FrameEncoder`` packing HIL_ACTUATOR_CONTROLS), control (controller + monitor),
and the remainder (transport, scheduling, telemetry) by difference.

``--clients pymavlink``: instead of receiving only, each of the two links (GCS and API) is
read by a pymavlink client in a process of its own that decodes every frame (mavutil,
sectorpilot dialect), as a Python ground station or test script would; the speed is taken
from the API client's latest ATTITUDE, and each client's frames per wall second and the
frames it lost (gaps in the link's MAVLink sequence: datagrams the kernel dropped because
the client fell behind) are printed. ``--tlog``: the autopilot writes its .tlog too.
"""

from __future__ import annotations

import argparse
import collections
import math
import socket
import statistics
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

import numpy as np

from airframes import load_airframe
from autopilot.core import FlightController, PositionSetpoint, VehicleState
from autopilot.estimation import Estimator
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import actuator_controls
from autopilot.params import ParamStore
from autopilot.state_source import EstimatorSource, GroundTruthSource
from gcs_tools.launcher import Sitl, SitlOptions
from mavkit.frames import FrameDecoder, FrameEncoder
from mavkit.geo import PX4_SITL_HOME
from sim import Simulator, parse_effects
from sim.hil_messages import HilEncoder, clamp_controls, decode_datagram
from sim.sensors import SensorParams, Sensors

FLIGHT_S = 201.0


class Sink:
    """A ground station on this machine: it receives every datagram of one link, as
    QGroundControl or MAVSDK would, and reads the vehicle's simulation time from the
    latest ATTITUDE (time_boot_ms is simulation time in lockstep)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.port = self.sock.getsockname()[1]
        self.recent: collections.deque[bytes] = collections.deque(maxlen=16)
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self):
        while True:
            try:
                self.recent.append(self.sock.recv(65535))
            except OSError:
                return

    def sim_time_s(self) -> float:
        for data in reversed(list(self.recent)):        # newest first
            parser = mav.MAVLink(None)
            parser.robust_parsing = True
            times = [m.time_boot_ms for m in parser.parse_buffer(data) or [] if m.get_type() == "ATTITUDE"]
            if times:
                return max(times) * 1e-3
        return 0.0

    def close(self):
        self.sock.close()


CLIENT_REPORT_S = 0.1


def client_main(port: int) -> None:
    """``--client PORT`` (internal): a pymavlink ground station decoding every frame of a link;
    every CLIENT_REPORT_S prints ``latest ATTITUDE time_boot_ms, frames decoded, frames lost``."""
    from pymavlink import mavutil

    from autopilot.mavlink.dialect import use_dialect
    use_dialect(make_current=False)
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, dialect="sectorpilot")
    t_ms, frames, last = 0, 0, time.monotonic()
    print("ready", flush=True)
    while True:
        msg = conn.recv_msg()
        if msg is None:
            conn.select(0.05)
        else:
            frames += 1
            if msg.get_type() == "ATTITUDE":
                t_ms = msg.time_boot_ms
        now = time.monotonic()
        if now - last >= CLIENT_REPORT_S:
            last = now
            print(t_ms, frames, conn.mav_loss, flush=True)


class Client:
    """A ``client_main`` process on a free port; its latest report."""

    def __init__(self):
        probe = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        probe.bind(("127.0.0.1", 0))
        self.port = probe.getsockname()[1]
        probe.close()
        self.proc = subprocess.Popen([sys.executable, __file__, "--client", str(self.port)],
                                     stdout=subprocess.PIPE, text=True, bufsize=1)
        assert self.proc.stdout.readline().strip() == "ready"
        self.report = (0, 0, 0)
        self.reports: list[tuple[float, int, int, int]] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self):
        for line in self.proc.stdout:
            t_ms, frames, lost = map(int, line.split())
            self.report = (t_ms, frames, lost)
            self.reports.append((time.perf_counter(), t_ms, frames, lost))

    def sim_time_s(self) -> float:
        return self.report[0] * 1e-3

    def between(self, w0: float, w1: float) -> tuple[float, float]:
        """(frames decoded per wall second, fraction lost) between two wall times."""
        inside = [r for r in self.reports if w0 <= r[0] <= w1]
        if len(inside) < 2:
            return math.nan, math.nan
        (a, _, f0, l0), (b, _, f1, l1) = inside[0], inside[-1]
        frames, lost = f1 - f0, l1 - l0
        return frames / (b - a), lost / max(frames + lost, 1)

    def close(self):
        self.proc.kill()
        self.proc.wait()


def rss_mb(pid: int) -> float:
    """Resident memory of a process, MB (VmRSS of /proc)."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def lockstep_ratio(name: str, effects: str, pin: str, record: bool,
                   source: str = "ground-truth", clients: str = "none", clock: str = "auto",
                   tlog: bool = False) -> tuple[float, float, list]:
    """(simulated seconds per wall second over 190 s of flight, the autopilot's RSS in MB,
    with pymavlink clients each one's (frames per wall second, fraction lost))."""
    sinks = [Client(), Client()] if clients == "pymavlink" else [Sink(), Sink()]
    estimator = source == "estimator"
    with tempfile.TemporaryDirectory() as tmp:
        options = SitlOptions(airframe=name, speed="max", flight=None if estimator else "paper",
                              effects=effects, state_source=source,
                              sensors="realistic" if estimator else "measured",
                              record=Path(tmp) / "t.csv" if record else None,
                              log_dir=Path(tmp) if tlog else None,
                              hil_port=0, gcs_port=sinks[0].port, api_port=sinks[1].port,
                              gcs_local_port=0, api_local_port=0, pin_cpu=pin, telemetry_clock=clock)
        runner = Sitl(options)
        try:
            with runner as ep:
                def reach(t_s: float) -> tuple[float, float]:
                    while (s := sinks[1].sim_time_s()) < t_s:
                        time.sleep(0.05)
                    return time.perf_counter(), s
                start_s = 0.0
                if estimator:                   # ready (aligned): take off to 5 m, then Hold
                    client = mav.MAVLink(None, srcSystem=255, srcComponent=190)
                    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
                        for msg in (mav.MAVLink_command_long_message(
                                        1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, float("nan"),
                                        float("nan"), float("nan"), 5.0),
                                    mav.MAVLink_command_long_message(
                                        1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)):
                            sock.sendto(msg.pack(client), ep.gcs_local)
                    start_s = reach(0.0)[1]
                (w0, s0), (w1, s1) = reach(start_s + 5.0), reach(start_s + FLIGHT_S - 6)
                stats = [sink.between(w0, w1) for sink in sinks] if clients == "pymavlink" else []
                return (s1 - s0) / (w1 - w0), rss_mb(runner.autopilot.proc.pid), stats
        finally:
            for sink in sinks:
                sink.close()


def per_step(f, n: int = 3000) -> float:
    t0 = time.perf_counter()
    for _ in range(n):
        f()
    return (time.perf_counter() - t0) / n * 1e6


def split(name: str, effects: frozenset, source: str = "ground-truth") -> dict[str, float]:
    af = load_airframe(name)
    params = ParamStore(af)
    config = params.controller_config()
    sim = Simulator(af, effects=effects, initial_position_ned_m=(0, 0, -1), start_hovering=True)
    fc, monitor = FlightController(config, (0, 0, -1)), params.stability_monitor()
    state = VehicleState(np.array([0, 0, -1.0]), np.zeros(3), np.zeros(3), np.zeros(3))
    setpoint = PositionSetpoint(np.array([1.0, 0.0, -1.0]), 0.3)
    out = fc.step(state, setpoint)
    encoder = HilEncoder()
    encoder_ap, fallback = FrameEncoder(1, 1), mav.MAVLink(None)
    decoder = FrameDecoder([mav.MAVLink_odometry_message, mav.MAVLink_hil_state_quaternion_message],
                           fallback, lazy=[mav.MAVLink_hil_sensor_message, mav.MAVLink_hil_gps_message])
    time_usec = [0]
    truth = GroundTruthSource()
    estimator = source == "estimator"
    sensors = Sensors(SensorParams(), imu_period_s=config.Ts_s) if estimator else None
    estimate = EstimatorSource(Estimator(), PX4_SITL_HOME)
    counts = [0]

    def sim_side():
        time_usec[0] += 10_000
        if not estimator:
            return encoder.datagram(time_usec[0], sim.measure(), sim.wind_ned_m_s)
        readings = sensors.sample(time_usec[0] * 1e-6, sim.true_signals()[0])
        return encoder.datagram(time_usec[0], sim.measure(), sim.wind_ned_m_s, readings, sim.truth())

    def autopilot_side(datagram: bytes) -> bytes:
        messages = decoder.decode(datagram)
        if estimator:
            n = decoder.received(mav.MAVLink_hil_sensor_message)
            if n != counts[0]:
                counts[0] = n
                sensor = decoder.latest(mav.MAVLink_hil_sensor_message)
                time_usec[0] += 10_000
                estimate.step(time_usec[0], sensor, None)
        for msg in messages:
            if msg.get_type() == "ODOMETRY" and not estimator:
                truth.from_odometry(msg)
        return encoder_ap.frame(mav.MAVLink_hil_actuator_controls_message, time_usec[0], 1,
                                *actuator_controls(out.thrust_cmd_N, config.Tmax_N), 129)

    datagram = sim_side()
    answer = autopilot_side(datagram)
    return {"physics": per_step(lambda: sim.advance(out.thrust_cmd_N, config.Ts_s)),
            "sim MAVLink": per_step(lambda: clamp_controls(decode_datagram(answer)[1][0][1])
                                    and sim_side()),
            "autopilot MAVLink": per_step(lambda: autopilot_side(datagram)),
            "control": per_step(lambda: monitor.update(fc.step(state, setpoint).signals))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--effects", default="none")
    p.add_argument("--pin-cpu", default="auto")
    p.add_argument("--record", action="store_true", help="the simulator also writes its --record CSV")
    p.add_argument("--state-source", choices=("ground-truth", "estimator"), default="ground-truth")
    p.add_argument("--clients", choices=("none", "pymavlink"), default="none",
                   help="none: the links are received only; pymavlink: a client decoding every frame on each")
    p.add_argument("--telemetry-clock", choices=("sim", "wall", "auto"), default="auto")
    p.add_argument("--tlog", action="store_true", help="the autopilot writes its .tlog too")
    p.add_argument("--airframe", choices=("starmac", "hummingbird"), action="append",
                   help="only this airframe (repeatable; default both)")
    p.add_argument("--client", type=int, help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.client is not None:
        client_main(args.client)
        return
    flown = "takeoff and hover on the estimate" if args.state_source == "estimator" else "paper flight"
    print(f"two-process lockstep, {flown}, --speed max, effects {args.effects}, pin {args.pin_cpu}, "
          f"record {'on' if args.record else 'off'}, telemetry clock {args.telemetry_clock}, "
          f"tlog {'on' if args.tlog else 'off'}, two ground-station links "
          + ("each decoded by a pymavlink client" if args.clients == "pymavlink" else "read on this machine"))
    for name in args.airframe or ("starmac", "hummingbird"):
        runs = [lockstep_ratio(name, args.effects, args.pin_cpu, args.record, args.state_source,
                               args.clients, args.telemetry_clock, args.tlog)
                for _ in range(args.repeat)]
        ratios = [r for r, _, _ in runs]
        ratio = statistics.median(ratios)
        print(f"{name:12s} autopilot RSS {statistics.median(m for _, m, _ in runs):.0f} MB")
        for k, (_, _, stats) in enumerate(runs):
            if stats:
                print(f"  run {k + 1}: " + ", ".join(f"{link} client {fps:.0f} frames/s, {lost:.1%} lost"
                                                   for link, (fps, lost) in zip(("GCS", "API"), stats)))
        Ts = load_airframe(name).control.Ts_s
        step_us = Ts * 1e6 / ratio
        parts = split(name, parse_effects(args.effects), args.state_source)
        rest = step_us - sum(parts.values())
        print(f"{name:12s} {ratio:6.1f}x real time (median of {args.repeat}: "
              + ", ".join(f"{r:.1f}" for r in ratios) + f"); {step_us:.0f} us per step = "
              + ", ".join(f"{k} {v:.0f}" for k, v in parts.items()) + f", transport and the rest {rest:.0f}")


if __name__ == "__main__":
    main()
