"""A fleet at --speed 1: memory, CPU, lockstep health and tracking (run by hand, not a test).

    .venv/bin/python benchmarks/bench_fleet.py [--count 20] [--airframe starmac] [--seconds 60]
                                               [--flight paper] [--no-single] [--json OUT]

Starts ``sectorpilot sitl --count N``'s two processes (``python -m sim --count N``,
``python -m autopilot --count N``) on free ports, every vehicle flying the scripted
``--flight`` armed from its first sample (the paper's flight: a climb, steps in north, east
and down), its ground-station traffic received by this process on the one shared GCS port
(as QGroundControl would), then, unless ``--no-single``, one vehicle alone (the classic
pair) the same way. It reports, for the fleet and for the single vehicle:

* resident memory (VmRSS) of each process at the end of the flight, the total and per vehicle;
* CPU of each process over the flight (% of one core), and per vehicle;
* the lockstep's health from the simulator's counters over the measured window (from
  SETTLE_S after the start, read with SIGUSR1, to the stop; the start-up's apart): steps,
  re-sends (an answer missing for 100 ms), late steps (a step computed more than one
  control period after it was due at --speed 1);
* tracking per vehicle: the RMS and maximum distance of the true position (the simulator's
  record) from the flight's raw setpoint, and the largest distance from the single
  vehicle's true position at the same simulation time (lockstep: 0 if the fleet flies
  exactly what one vehicle flies).
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import os
import re
import signal
import socket
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from autopilot.flights import load_flight  # noqa: E402
from gcs_tools.launcher import Fleet, SitlOptions, free_udp_port_range  # noqa: E402
from tests.processes import cpu_s  # noqa: E402

COUNTERS = re.compile(r"sim: (?:vehicle (\d+): )?(counters|stopped after) (\d+) steps, (\d+) re-sent, (\d+) late")
SETTLE_S = 2.0
"""Wall seconds after the start before the measured window: every vehicle's first steps
(the autopilots' first control steps, all at once) are the start-up's, not the flight's."""


def rss_kib(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return 0


class Sink:
    """The shared ground-station port: receives every vehicle's datagrams (QGroundControl)."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.datagrams = 0
        self.senders: set = set()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        while not self._stop.is_set():
            try:
                _, sender = self.sock.recvfrom(65535)
            except OSError:
                continue
            self.datagrams += 1
            self.senders.add(sender)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(1.0)
        self.sock.close()


def read_truth(path: Path) -> list[tuple[float, float, float, float]]:
    with open(path, newline="") as f:
        return [(float(r["t"]), float(r["north"]), float(r["east"]), float(r["down"]))
                for r in csv.DictReader(f)]


def tracking(rows, flight, until_s: float) -> dict:
    """RMS and max distance of the true position from the raw setpoint, t <= until_s."""
    errors = []
    for t, n, e, d in rows:
        if t > until_s:
            break
        sp, _ = flight.setpoint(t)
        errors.append(math.dist((n, e, d), tuple(float(v) for v in sp)))
    return {"rms_m": math.sqrt(sum(x * x for x in errors) / len(errors)) if errors else None,
            "max_m": max(errors) if errors else None, "rows": len(errors)}


def run(count: int, airframe: str, seconds: float, flight_name: str, out: Path, per_process: int) -> dict:
    sink = Sink()
    record = out / ("truth.csv" if count > 1 else "truth-single.csv")
    options = SitlOptions(airframe=airframe, speed="1", log_dir=None, flight=flight_name, record=record,
                          count=count, hil_port=0, gcs_port=sink.port,
                          api_port=free_udp_port_range(count), gcs_local_port=0, api_local_port=0,
                          pin_cpu="none", per_process=per_process)
    sitl = Fleet(options)
    try:
        t0 = time.monotonic()
        sitl.start()
        started_s = time.monotonic() - t0
        pids = {f"{child.name} {n // 2}": child.proc.pid for n, child in enumerate(sitl.processes())}
        time.sleep(SETTLE_S)
        for pair in sitl.pairs:
            os.kill(pair.sim.proc.pid, signal.SIGUSR1)      # the counters at the window's start
        cpu0 = {name: cpu_s(pid) for name, pid in pids.items()}
        w0 = time.monotonic()
        time.sleep(seconds)
        wall = time.monotonic() - w0
        cpu = {name: 100.0 * (cpu_s(pid) - cpu0[name]) / wall for name, pid in pids.items()}
        rss = {name: rss_kib(pid) for name, pid in pids.items()}
    finally:
        # the simulators first: their counters then cover the flight only (an autopilot
        # stopped first would leave its simulator re-sending the last step meanwhile)
        for pair in sitl.pairs:
            if pair.sim is not None:
                pair.sim.stop()
        sitl.stop()
        sink.close()
    at = {"counters": {}, "stopped after": {}}
    for first, pair in zip(range(0, count, per_process), sitl.pairs):
        for line in pair.sim.drain():
            m = COUNTERS.search(line)
            if m:
                at[m.group(2)][first + int(m.group(1) or 0)] = [int(m.group(i)) for i in (3, 4, 5)]
    counters = {}
    for k, end in at["stopped after"].items():
        start = at["counters"].get(k, [0, 0, 0])
        counters[k] = {"steps": end[0] - start[0], "resends": end[1] - start[1], "late": end[2] - start[2],
                       "startup_resends": start[1], "startup_late": start[2]}
    flight = load_flight(flight_name)
    truths = [read_truth(sitl.options.vehicle_record(k)) for k in range(count)]
    total_rss = sum(rss.values())
    return {
        "count": count, "airframe": airframe, "wall_s": wall, "start_s": started_s, "pairs": len(sitl.pairs),
        "rss_kib": rss, "rss_total_mib": total_rss / 1024, "rss_per_vehicle_mib": total_rss / 1024 / count,
        "cpu_percent": cpu, "cpu_total_percent": sum(cpu.values()),
        "cpu_per_vehicle_percent": sum(cpu.values()) / count,
        "counters": [counters.get(k) for k in range(count)],
        "gcs_datagrams": sink.datagrams, "gcs_senders": len(sink.senders),
        "truths": truths, "flight": flight,
    }


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--count", type=int, default=20)
    p.add_argument("--airframe", default="starmac")
    p.add_argument("--seconds", type=float, default=60.0, help="wall seconds of flight measured")
    p.add_argument("--flight", default="paper")
    p.add_argument("--per-process", type=int, default=20, help="vehicles per process pair (default 20)")
    p.add_argument("--no-single", action="store_true", help="skip the single-vehicle reference")
    p.add_argument("--json", type=Path, help="write the figures here")
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        fleet = run(args.count, args.airframe, args.seconds, args.flight, out, args.per_process)
        single = None if args.no_single else run(1, args.airframe, args.seconds, args.flight, out, 1)
    flight = fleet["flight"]
    # the common span of every record (each vehicle started within the launcher's start-up)
    until = min(rows[-1][0] for rows in fleet["truths"] + (single["truths"] if single else []))
    report = {"command": " ".join(sys.argv), "count": args.count, "airframe": args.airframe,
              "flight": args.flight, "compared_until_s": until}
    for name, r in (("fleet", fleet), ("single", single)):
        if r is None:
            continue
        steps = [c["steps"] for c in r["counters"] if c]
        report[name] = {
            "processes": 2 * r["pairs"], "start_s": round(r["start_s"], 1), "wall_s": round(r["wall_s"], 1),
            "rss_kib": r["rss_kib"], "rss_total_mib": round(r["rss_total_mib"], 1),
            "rss_per_vehicle_mib": round(r["rss_per_vehicle_mib"], 1),
            "cpu_percent": {k: round(v, 1) for k, v in r["cpu_percent"].items()},
            "cpu_total_percent": round(r["cpu_total_percent"], 1),
            "cpu_per_vehicle_percent": round(r["cpu_per_vehicle_percent"], 2),
            "steps_min_max": [min(steps), max(steps)] if steps else None,
            "resends_total": sum(c["resends"] for c in r["counters"] if c),
            "late_total": sum(c["late"] for c in r["counters"] if c),
            "startup_resends_total": sum(c["startup_resends"] for c in r["counters"] if c),
            "startup_late_total": sum(c["startup_late"] for c in r["counters"] if c),
            "vehicles_with_counters": len(steps),
            "gcs_datagrams": r["gcs_datagrams"], "gcs_senders": r["gcs_senders"],
            "tracking": [tracking(rows, flight, until) for rows in r["truths"]],
        }
    if single is not None:
        ref = {round(t, 6): (n, e, d) for t, n, e, d in single["truths"][0] if t <= until}
        report["fleet"]["max_deviation_from_single_m"] = [
            max((math.dist((n, e, d), ref[round(t, 6)]) for t, n, e, d in rows if round(t, 6) in ref),
                default=None) for rows in fleet["truths"]]
    text = json.dumps(report, indent=1)
    if args.json:
        args.json.write_text(text)
    f = report["fleet"]
    print(f"fleet of {args.count} ({args.airframe}, --speed 1, flight {args.flight}, {f['wall_s']} s measured, "
          f"{f['processes']} processes):")
    print("  RSS     " + ", ".join(f"{k} {v / 1024:.0f} MiB" for k, v in f["rss_kib"].items())
          + f": total {f['rss_total_mib']} MiB, {f['rss_per_vehicle_mib']} MiB per vehicle")
    print("  CPU     " + ", ".join(f"{k} {v} %" for k, v in f["cpu_percent"].items())
          + f" of a core: {f['cpu_total_percent']} % ({f['cpu_per_vehicle_percent']} % per vehicle)")
    print(f"  steps   {f['steps_min_max']} per vehicle in the window, {f['resends_total']} re-sent, "
          f"{f['late_total']} late (all vehicles); before it (start-up, {SETTLE_S:g} s): "
          f"{f['startup_resends_total']} re-sent, {f['startup_late_total']} late")
    rms = [t["rms_m"] for t in f["tracking"]]
    print(f"  tracking vs raw setpoint: RMS {min(rms):.4f}..{max(rms):.4f} m over t <= {until:.1f} s")
    if single is not None:
        s = report["single"]
        dev = report["fleet"]["max_deviation_from_single_m"]
        print(f"single vehicle: RSS {s['rss_total_mib']} MiB, CPU {s['cpu_total_percent']} %, "
              f"{s['resends_total']} re-sent, {s['late_total']} late, tracking RMS "
              f"{s['tracking'][0]['rms_m']:.4f} m")
        print(f"  fleet vs single: largest distance from the single vehicle's true position "
              f"{max(d for d in dev if d is not None):.3g} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
