"""Speed of the in-process verification flight (run by hand, not a test).

    .venv/bin/python benchmarks/bench_verify.py [--repeat 5] [--effects all]
    .venv/bin/python benchmarks/bench_verify.py --state-source estimator [--repeat 5]
    .venv/bin/python benchmarks/bench_verify.py --errors 0-5          # estimator, per seed
    .venv/bin/python benchmarks/bench_verify.py --sensitivity         # one real sensor at a time
    .venv/bin/python benchmarks/bench_verify.py --outage 0-3          # GPS off 35-45 s, per seed

``--state-source estimator`` flies both airframes on the estimator and, in the same run
(the machine's load varies), on the ground truth, and prints both rates (simulated seconds,
the estimator's 20 s run-up included, per wall second). ``--errors`` prints, per airframe
and seed, the estimation error and the Table II margins with the estimator in the loop
(docs/estimation.md section 6, docs/verification.md). ``--sensitivity`` flies seed 0 with
exact sensors and then with one sensor's real model at a time (docs/verification.md,
"Which loops move").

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
from verification.run import ESTIMATOR, GROUND_TRUTH, run_verification, vehicle_state
from verification.schema import LOOP_NAMES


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


def seeds(text: str) -> list[int]:
    first, _, last = text.partition("-")
    return list(range(int(first), int(last or first) + 1))


def margins(r) -> str:
    return ", ".join(f"{LOOP_NAMES[x.loop]} {x.margin:.3g}{' VIOLATED' if x.status.key == 'violated' else ''}"
                     for x in r.reports)


def errors(seed_list: list[int]) -> None:
    """The estimation error (max over the flight) and the margins, per airframe and seed."""
    flight = load_flight("paper")
    print("paper flight on the estimator (EKF2_HGT_REF 0), default sensors; max |error| over the flight;"
          " 'own' = estimate - truth - the receiver's own position error")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        for seed in seed_list:
            r = run_verification(af, flight, seed=seed, state_source=ESTIMATOR)
            e = r.estimation_errors()
            dp, dv, de = r.estimation.errors(np.array(r.trace.zeta_ned_m))
            gps = np.array(r.estimation.gps_error_ned_m)
            own = dp - gps
            print(f"{af.name:12s} seed {seed}: position h {e['position_m']['horizontal_max']:.2f} m "
                  f"(gps {np.hypot(gps[:, 0], gps[:, 1]).max():.2f}, own {np.hypot(own[:, 0], own[:, 1]).max():.2f}), "
                  f"v {e['position_m']['vertical_max']:.2f} m; velocity h {e['velocity_m_s']['horizontal_max']:.3f} "
                  f"v {e['velocity_m_s']['vertical_max']:.3f} m/s (rms {max(e['velocity_ned_m_s']['rms']):.3f}); "
                  f"roll, pitch, yaw {', '.join(f'{v:.2f}' for v in np.degrees(e['euler_rad']['max']))} deg; "
                  f"bias error gyro {np.abs(e['gyro_bias_error_rad_s']).max():.1e} rad/s, accel "
                  f"{np.abs(e['accel_bias_error_m_s2']).max():.3f} m/s^2; landed {e['landed_s']:.2f} s; "
                  f"margins: {margins(r)}", flush=True)


def outage(seed_list: list[int], start_s: float = 35.0, stop_s: float = 45.0) -> None:
    """GPS off over ``start_s..stop_s`` of the paper flight's hover: the drift and the recovery."""
    from sim.sensors import FAILURE_OFF
    from verification.run import SensorFailure
    flight = load_flight("paper")
    print(f"paper flight on the estimator, GPS off {start_s:g}..{stop_s:g} s; 'own' = estimate - truth - "
          "the receiver's own error, horizontal")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        for seed in seed_list:
            r = run_verification(af, flight, seed=seed, state_source=ESTIMATOR,
                                 sensor_failures=[SensorFailure("gps", FAILURE_OFF, start_s, stop_s)])
            t = np.array(r.trace.t_s)
            dp, dv, de = r.estimation.errors(np.array(r.trace.zeta_ned_m))
            own = dp - np.array(r.estimation.gps_error_ned_m)
            h = np.hypot(own[:, 0], own[:, 1])
            during = (t >= start_s) & (t < stop_s)
            late = np.nonzero((t >= stop_s) & (h >= 0.6))[0]
            back = t[late[-1]] - stop_s + (t[1] - t[0]) if len(late) else 0.0
            print(f"{af.name:12s} seed {seed}: own before {h[(t >= start_s - 10) & (t < start_s)].max():.2f} m, "
                  f"during {h[during].max():.2f} m; velocity {np.hypot(dv[:, 0], dv[:, 1])[during].max():.2f} m/s; "
                  f"tilt {np.degrees(np.abs(de[during][:, :2])).max():.2f} deg; under 0.6 m {back:.2f} s after "
                  f"the fixes return", flush=True)


def sensitivity() -> None:
    """Seed 0 with exact sensors, then each sensor's real model alone; the margins."""
    from dataclasses import replace

    from sim.sensors import SensorParams
    real, exact = SensorParams(), SensorParams.ideal()
    exact = replace(exact, gyro=replace(exact.gyro, noise_density_rad_s_rthz=1e-9),   # not "stuck"
                    accel=replace(exact.accel, noise_density_m_s2_rthz=1e-9))
    variants = {"none (exact)": exact, **{unit: replace(exact, **{unit: getattr(real, unit)})
                                          for unit in ("gyro", "accel", "gps", "baro", "mag")},
                "all": real}
    flight = load_flight("paper")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        for label, sensors in variants.items():
            params = ParamStore(af)
            params.set("EKF2_HGT_REF", 0)
            if label not in ("gps", "all"):
                params.set("EKF2_GPS_DELAY", 0.0)          # the exact receiver has no latency
            r = run_verification(af, flight, seed=0, state_source=ESTIMATOR, sensors=sensors, params=params)
            print(f"{af.name:12s} real sensor {label:13s} margins: {margins(r)}", flush=True)


def rate(af, flight, effects, source: str, repeat: int) -> list[float]:
    run_verification(af, flight, effects=effects, state_source=source)      # warm-up (numba cache)
    return [run_verification(af, flight, effects=effects, state_source=source).real_time_ratio
            for _ in range(repeat)]


def split_estimator(name: str, steps: int = 5000) -> dict[str, float]:
    """Microseconds per control step of the sensors' sampling and of the estimator's step,
    aligned and aided (on the ground), and of a full status."""
    from dataclasses import replace

    from autopilot.estimation import Estimator, EstimatorConfig
    from sim.sensors import Sensors
    af = load_airframe(name)
    Ts = af.control.Ts_s
    sim = Simulator(af, initial_position_ned_m=(0, 0, 0))
    sensors = Sensors(seed=0, imu_period_s=Ts)
    est = Estimator(replace(ParamStore(af).build(EstimatorConfig), mag_decl_deg=sensors.declination_deg))
    y = sim.true_signals()[0]
    t = [0.0]

    def sample():
        t[0] += Ts
        return sensors.sample(t[0], y)

    def step(r):
        est.step(t[0], r.gyro_frd_rad_s, r.accel_frd_m_s2, r.mag_frd_gauss,
                 None if r.baro is None else r.baro.pressure_alt_m, r.gps)
    for _ in range(int(12.0 / Ts)):
        step(sample())
    assert est.ready, est.reason
    readings = []
    t0 = time.perf_counter()
    for _ in range(steps):
        readings.append(sample())
    sensors_us = (time.perf_counter() - t0) / steps * 1e6
    t1 = time.perf_counter()
    for r in readings:
        t[0] = r.time_s
        step(r)
    estimator_us = (time.perf_counter() - t1) / steps * 1e6
    t2 = time.perf_counter()
    for _ in range(200):
        est.status()
    return {"sensors": sensors_us, "estimator": estimator_us,
            "status": (time.perf_counter() - t2) / 200 * 1e6}


def compare(repeat: int, effects: frozenset) -> None:
    """Estimator and ground truth in the same run, both airframes."""
    import os
    flight = load_flight("paper")
    print(f"paper flight ({flight.duration_s:g} s; the estimator adds its 20 s run-up), physics 1 kHz, "
          f"effects: {', '.join(sorted(effects)) or 'none'}; load average {os.getloadavg()[0]:.2f}")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        for source in (GROUND_TRUTH, ESTIMATOR):
            ratios = rate(af, flight, effects, source, repeat)
            print(f"{af.name:12s} {source:12s} {statistics.median(ratios):7.1f}x real time (median of "
                  f"{repeat}; min {min(ratios):.1f}, max {max(ratios):.1f}); per control step "
                  f"{1e6 * af.control.Ts_s / statistics.median(ratios):.0f} us", flush=True)
        parts = split_estimator(name)
        print(f"{'':12s} estimator parts per control step: sensors.sample {parts['sensors']:.1f} us, "
              f"Estimator.step {parts['estimator']:.1f} us; a full status() {parts['status']:.0f} us "
              f"(every {5 * 10} steps)", flush=True)
    print(f"load average after: {os.getloadavg()[0]:.2f}")


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--repeat", type=int, default=5)
    p.add_argument("--effects", default=None, help="default: all (ground truth), none (estimator)")
    p.add_argument("--state-source", choices=(GROUND_TRUTH, ESTIMATOR), default=GROUND_TRUTH)
    p.add_argument("--errors", metavar="SEEDS", help="e.g. 0-5: estimation error and margins per seed")
    p.add_argument("--sensitivity", action="store_true", help="margins with one real sensor at a time")
    p.add_argument("--outage", metavar="SEEDS", help="e.g. 0-3: a 10 s GPS outage in hover per seed")
    args = p.parse_args()
    if args.outage:
        return outage(seeds(args.outage))
    if args.errors:
        return errors(seeds(args.errors))
    if args.sensitivity:
        return sensitivity()
    if args.state_source == ESTIMATOR:
        return compare(args.repeat, parse_effects(args.effects or "none"))
    args.effects = args.effects or "all"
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
