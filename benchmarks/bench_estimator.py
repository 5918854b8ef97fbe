"""The estimator's cost and error (run by hand; this is not a test).

    .venv/bin/python benchmarks/bench_estimator.py speed [--repeats 7]
    .venv/bin/python benchmarks/bench_estimator.py memory
    .venv/bin/python benchmarks/bench_estimator.py error [--seeds 1-6]

``speed``: wall time per control step of ``Estimator.step`` (aided, Hummingbird 100 Hz,
magnetometer and baro at 50 Hz, GPS at 5 Hz) and of ``Sensors.sample``, with the kernels
compiled by numba and as plain numpy (``SECTORPILOT_NO_NUMBA=1``, in a subprocess);
minimum and median over the repeats of 1000 steps. ``memory``: resident memory of a fresh
process after importing the estimator and running one step, with and without numba.
``error``: the estimation error over the paper flight (controller on the truth), per
airframe and seed, as docs/estimation.md reports it.
"""

from __future__ import annotations

import argparse
import copy
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

TS = 0.01


def _readings():
    from sim import Simulator
    from sim.sensors import SensorParams, Sensors
    sim = Simulator("hummingbird", seed=3, initial_position_ned_m=(0, 0, -1), start_hovering=True)
    sensors = Sensors(SensorParams(), seed=3, imu_period_s=TS)
    y = sim.true_signals()[0]
    rows = []
    for i in range(2500):
        r = sensors.sample(i * TS, y)
        rows.append((i * TS, r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss,
                     None if r.baro is None else r.baro.pressure_alt_m, r.gps))
    return sensors, y, rows


def speed(repeats: int) -> None:
    from autopilot.estimation import NUMBA, Estimator, EstimatorConfig
    sensors, y, rows = _readings()
    est = Estimator(EstimatorConfig(mag_decl_deg=sensors.declination_deg, req_gps_h_s=1.0),
                    initial_height_m=1.0)
    for row in rows[:1500]:
        est.step(*row)
    assert est.ready, est.reason
    times = []
    for _ in range(repeats):
        e = copy.deepcopy(est)
        t0 = time.perf_counter()
        for row in rows[1500:]:
            e.step(*row)
        times.append((time.perf_counter() - t0) / 1000 * 1e6)
    s = copy.deepcopy(sensors)
    sensor_times = []
    for r in range(repeats):
        t0 = time.perf_counter()
        for i in range(1000):
            s.sample(30.0 + (r * 1000 + i) * TS, y)
        sensor_times.append((time.perf_counter() - t0) / 1000 * 1e6)
    print(f"{'numba' if NUMBA else 'numpy'}: Estimator.step {min(times):.1f} us min, "
          f"{statistics.median(times):.1f} us median; Sensors.sample {min(sensor_times):.1f} us min")


def memory() -> None:
    code = ("import autopilot.core, autopilot.estimation as e; "
            "est = e.Estimator(); est.step(0.0, (0, 0, 0), (0, 0, -9.8)); "
            "est.step(0.01, (0, 0, 0), (0, 0, -9.8)); import sys; "
            "rss = [l for l in open('/proc/self/status') if l.startswith('VmRSS')][0].split()[1]; "
            "print(e.NUMBA, 'numba' in sys.modules, int(rss) // 1024)")
    base = ("import autopilot.core, sys; "
            "rss = [l for l in open('/proc/self/status') if l.startswith('VmRSS')][0].split()[1]; "
            "print(int(rss) // 1024)")
    env0 = dict(os.environ, SECTORPILOT_NO_NUMBA="1", PYTHONPATH=str(REPO))
    before = subprocess.run([sys.executable, "-c", base], env=env0, capture_output=True, text=True,
                            check=True).stdout.split()
    print(f"autopilot.core alone: {before[0]} MB resident")
    for flag in ("0", "1"):
        env = dict(os.environ, SECTORPILOT_NO_NUMBA=flag, PYTHONPATH=str(REPO))
        out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                             check=True).stdout.split()
        print(f"autopilot.core + estimator, {'numba' if out[0] == 'True' else 'numpy'} "
              f"(numba imported: {out[1]}): {out[2]} MB resident")


def error(seeds: range) -> None:
    from tests.estimation.flying import fly
    print("airframe seed | horiz max m | horiz-gps max | vert max (gps) | vert-gps max | "
          "vel h/v max m/s | roll,pitch / yaw max deg | bias err gyro rad/s, accel m/s^2")
    for airframe in ("hummingbird", "starmac"):
        for seed in seeds:
            run = fly(airframe, seed=seed)
            dp, dv, de = run.errors(run.align_s)
            g = run.arrays(run.align_s)["gps_error"]
            e = run.estimator.status()
            print(f"{airframe:11s} {seed} | {np.hypot(dp[:, 0], dp[:, 1]).max():.2f} | "
                  f"{np.hypot(*(dp - g)[:, :2].T).max():.2f} | {np.abs(dp[:, 2]).max():.2f} "
                  f"({np.abs(g[:, 2]).max():.2f}) | {np.abs((dp - g)[:, 2]).max():.2f} | "
                  f"{np.abs(dv[:, :2]).max():.3f}/{np.abs(dv[:, 2]).max():.3f} | "
                  f"{np.abs(de[:, :2]).max():.2f} / {np.abs(de[:, 2]).max():.2f} | "
                  f"{np.abs(np.subtract(e.gyro_bias_rad_s, run.sensors.gyro.bias)).max():.1e}, "
                  f"{np.abs(np.subtract(e.accel_bias_m_s2, run.sensors.accel.bias)).max():.3f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("what", choices=("speed", "memory", "error"))
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--seeds", default="1-6", help="a range FIRST-LAST")
    parser.add_argument("--numpy", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.what == "speed":
        speed(args.repeats)
        if not args.numpy:
            env = dict(os.environ, SECTORPILOT_NO_NUMBA="1")
            subprocess.run([sys.executable, __file__, "speed", "--numpy", "--repeats", "3"],
                           env=env, check=True)
    elif args.what == "memory":
        memory()
    else:
        first, _, last = args.seeds.partition("-")
        error(range(int(first), int(last or first) + 1))


if __name__ == "__main__":
    main()
