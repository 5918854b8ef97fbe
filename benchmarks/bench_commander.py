"""The commander's cost per control step, and the ground-truth state source's (run by hand).

    .venv/bin/python benchmarks/bench_commander.py [--steps 20000] [--repeat 7]

A hovering vehicle's Commander (the four loops' sector watch included) updated with a GCS
heartbeat every second of simulation time and nothing failing, and
``GroundTruthSource.from_odometry`` on a valid ODOMETRY; prints the best and the median
microseconds per call over the repeats (the machine's load shows in the median).
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from airframes import load_airframe
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.translate import euler_to_quaternion
from autopilot.navigator.modes import FlightMode
from autopilot.params import ParamStore
from autopilot.state_source import ALL_VALID, GroundTruthSource
from autopilot.vehicle import Vehicle


def per_call_us(fn, steps: int, repeat: int) -> tuple[float, float]:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(steps)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return min(times), statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=20000)
    p.add_argument("--repeat", type=int, default=7)
    args = p.parse_args()
    commander = Vehicle(ParamStore(load_airframe("starmac"))).commander

    def commander_steps(n: int) -> None:
        for k in range(n):
            t = k * 0.01
            if k % 100 == 0:
                commander.gcs_heartbeat(t)
            commander.update(t, True, FlightMode.HOLD, False, ALL_VALID, False, None, None, False, False)

    q = euler_to_quaternion(0.01, 0.02, 0.3)
    msg = mav.MAVLink_odometry_message(1, 1, 1, 1.0, 2.0, -3.0, list(q), 0.1, 0.2, 0.3, 0.01, 0.02, 0.03,
                                       [math.nan] * 21, [math.nan] * 21)
    source = GroundTruthSource()

    def source_steps(n: int) -> None:
        for _ in range(n):
            source.from_odometry(msg)

    for name, fn in (("Commander.update", commander_steps), ("GroundTruthSource.from_odometry", source_steps)):
        best, median = per_call_us(fn, args.steps, args.repeat)
        print(f"{name:34s} best {best:5.2f} us   median {median:5.2f} us")


if __name__ == "__main__":
    main()
