"""Speed of the in-process verification flight (run by hand, not a test).

    .venv/bin/python benchmarks/bench_verify.py [--repeat 5] [--effects all]

Flies the `paper` flight (201 s) for both airframes with physics at 1 kHz and
prints simulated seconds per wall second (median of the repeats) and the
per-step cost split: controller, monitor, simulator (``advance`` plus the raw
signal reads and the VehicleState the loop builds), and the loop around them
(setpoint, trace, reports) by difference. For reference it also prints what
``measure()`` + ``truth()`` (the Measurement objects the loop no longer builds)
would add.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from airframes import load_airframe
from autopilot.core import PositionSetpoint
from autopilot.flights import load_flight
from autopilot.params import ParamStore
from sim import Simulator, parse_effects
from verification.run import run_verification, vehicle_state


def split(name: str, effects: frozenset, steps: int = 5000) -> dict[str, float]:
    """Microseconds per control step of each part, measured on their own."""
    af = load_airframe(name)
    params = ParamStore(af)
    config = params.controller_config()
    from autopilot.core import FlightController
    sim = Simulator(af, effects=effects, initial_position_ned_m=(0, 0, -1), start_hovering=True)
    fc, monitor = FlightController(config, (0, 0, -1)), params.stability_monitor()
    state = vehicle_state(sim.measured_signals()[0])
    setpoint = PositionSetpoint(np.array([1.0, 0.0, -1.0]), 0.3)
    out = fc.step(state, setpoint)

    def per_step(f) -> float:
        t0 = time.perf_counter()
        for _ in range(steps):
            f()
        return (time.perf_counter() - t0) / steps * 1e6
    return {"controller": per_step(lambda: fc.step(state, setpoint)),
            "monitor": per_step(lambda: monitor.update(out.signals)),
            "simulator": per_step(lambda: (sim.advance(out.thrust_cmd_N, config.Ts_s),
                                           vehicle_state(sim.measured_signals()[0]), sim.true_signals())),
            "(measure+truth)": per_step(lambda: (sim.measure(), sim.truth()))}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--effects", default="all")
    args = p.parse_args()
    effects = parse_effects(args.effects)
    flight = load_flight("paper")
    print(f"paper flight ({flight.duration_s:g} s), physics 1 kHz, effects: {args.effects}")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        run_verification(af, flight, effects=effects)               # warm-up (numba cache, imports)
        ratios = []
        for _ in range(args.repeat):
            r = run_verification(af, flight, effects=effects)
            ratios.append(r.sim_time_s / r.wall_time_s)
        parts = split(name, effects)
        steps_per_s = 1.0 / af.control.Ts_s
        total_us = 1e6 / (statistics.median(ratios) * steps_per_s)
        reference = parts.pop("(measure+truth)")
        loop = total_us - sum(parts.values())
        print(f"{af.name:12s} {statistics.median(ratios):7.1f}x real time (median of {args.repeat}; "
              f"min {min(ratios):.1f}, max {max(ratios):.1f}); per control step {total_us:.0f} us = "
              + ", ".join(f"{k} {v:.0f}" for k, v in parts.items()) + f", loop and trace {loop:.0f}"
              f" (Measurement objects would add {reference:.0f})")


if __name__ == "__main__":
    main()
