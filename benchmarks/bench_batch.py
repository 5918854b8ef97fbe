"""Speed of the batch kernel against the single-vehicle flight, in one run (by hand, not a test).

    nice -n 10 .venv/bin/python benchmarks/bench_batch.py [--vehicles 256] [--repeat 3]

For each airframe, the ``paper`` flight (201 s) with effects off at the airframe's rates
(Hummingbird 100 Hz control, STARMAC 50 Hz; physics 1 kHz): simulated vehicle-seconds per
wall second of :func:`verification.run.run_verification` (one vehicle) and of
:func:`verification.batch.fly.fly_batch` (``--vehicles`` vehicles, masses and inertias
+-20 %, so that no two fly alike), on one core (the process runs one thread), and their
ratio. Medians of ``--repeat`` runs; the kernel's compilation (or loading from its cache)
is done before timing. Each rate is given per wall second and per CPU second of this
process (``time.process_time``): on a shared machine the wall-clock rate falls with the
other work (the load average is printed before and after), the CPU-time rate is what one
core of its own would do (less the cache the neighbours take).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
from dataclasses import replace

import numpy as np

from airframes import load_airframe
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from verification.batch.fly import BatchVehicle, fly_batch
from verification.run import run_verification


def vehicles(airframe, n: int, seed: int = 0) -> list[BatchVehicle]:
    rng = np.random.default_rng(seed)
    p = airframe.physical
    out = []
    for _ in range(n):
        plant = replace(airframe, physical=replace(
            p, m_kg=p.m_kg * rng.uniform(0.8, 1.2),
            I_b_kg_m2=tuple(i * rng.uniform(0.8, 1.2) for i in p.I_b_kg_m2)))
        out.append(BatchVehicle(ParamStore(airframe), plant))
    return out


def timed(f) -> tuple[float, float]:
    """(wall, CPU) seconds of one call."""
    t0, c0 = time.perf_counter(), time.process_time()
    f()
    return time.perf_counter() - t0, time.process_time() - c0


def rates(f, sim_s: float, repeat: int) -> tuple[float, float]:
    """Median simulated seconds per wall second and per CPU second."""
    runs = [timed(f) for _ in range(repeat)]
    return (statistics.median(sim_s / wall for wall, _ in runs),
            statistics.median(sim_s / cpu for _, cpu in runs))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--vehicles", type=int, default=256)
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--airframe", action="append", choices=["hummingbird", "starmac"],
                        help="default: both")
    args = parser.parse_args()
    flight = load_flight("paper")
    print(f"load average before: {' '.join(f'{x:.2f}' for x in os.getloadavg())}; "
          f"{args.vehicles} vehicles, paper flight ({flight.duration_s:g} s), effects off, physics 1 kHz")
    print(f"{'':<21}{'single (veh-s/s)':>20}{'batch (veh-s/s)':>20}{'ratio':>14}")
    print(f"{'airframe':<12}{'control':>9}" + f"{'wall':>10}{'CPU':>10}" * 3)
    for name in args.airframe or ["hummingbird", "starmac"]:
        airframe = load_airframe(name)
        fleet = vehicles(airframe, args.vehicles)
        fly_batch(airframe, flight, fleet[:8])                       # compile or load the kernel
        single = rates(lambda: run_verification(airframe, flight), flight.duration_s, args.repeat)
        batch = rates(lambda: fly_batch(airframe, flight, fleet), args.vehicles * flight.duration_s,
                      args.repeat)
        print(f"{airframe.name:<12}{1 / airframe.control.Ts_s:>7.0f} Hz{single[0]:>10.0f}{single[1]:>10.0f}"
              f"{batch[0]:>10.0f}{batch[1]:>10.0f}{batch[0] / single[0]:>9.0f}x{batch[1] / single[1]:>9.0f}x")
    print(f"load average after: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")


if __name__ == "__main__":
    main()
