"""Compile (or load from numba's cache) the project's three numba kernels, one per process:
``python -m tests.warm_kernels sim|estimator|batch``. Run by tests/conftest.py before the
workers start, so that a fresh checkout compiles each kernel once (5-8 s each) instead of in
every SITL process and campaign worker that starts at the same time."""

from __future__ import annotations

import sys
from dataclasses import replace


def warm(kernel: str) -> None:
    from airframes import load_airframe

    if kernel == "sim":
        from sim import Simulator
        for name in ("starmac", "hummingbird"):
            airframe = load_airframe(name)
            Simulator(airframe).advance([0.0] * 4, airframe.control.Ts_s)
    elif kernel == "estimator":
        from autopilot.__main__ import warm_up_estimator
        warm_up_estimator()
    elif kernel == "batch":
        from autopilot.flights import load_flight
        from autopilot.params import ParamStore
        from verification.batch.fly import BatchVehicle, fly_batch
        airframe = load_airframe("hummingbird")
        fly_batch(airframe, replace(load_flight("paper"), duration_s=0.05),
                  [BatchVehicle(ParamStore(airframe), airframe)])
    else:
        raise SystemExit(f"unknown kernel {kernel!r}: sim, estimator or batch")


KERNELS = ("sim", "estimator", "batch")

if __name__ == "__main__":
    warm(sys.argv[1])
