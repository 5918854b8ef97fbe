"""Speed of the simulator: simulated seconds per wall-clock second (run by hand).

    .venv/bin/python benchmarks/bench_sim.py [--duration 60] [--repeats 3]

For both airframes, effects none vs all, two scenarios flown closed-loop with a
tiny PD controller (defined here, so the benchmark does not depend on
``autopilot``) at the airframe's Ts: ``hover`` (hold 2 m) and ``manoeuvre``
(a 4 m square at up to 2 m/s with the paper's yaw sweep psi = pi sin(t/32)).
Only ``sim.advance`` + ``sim.measure`` are timed; the controller is not.
Prints medians over the repeats; this is not a test.
"""

from __future__ import annotations

import argparse
import math
import statistics
import time

from airframes import G_M_S2, load_airframe
from sim import Simulator
from sim._jit import NUMBA

SQUARE_NED_M = ((0.0, 0.0, -2.0), (4.0, 0.0, -2.0), (4.0, 4.0, -3.0), (0.0, 4.0, -2.0))


def setpoint(scenario: str, t: float):
    """Position and yaw setpoint of the scenario at time t."""
    if scenario == "hover":
        return (0.0, 0.0, -2.0), 0.0
    return SQUARE_NED_M[int(t // 5.0) % 4], math.pi * math.sin(0.03125 * t)


def pd_thrusts(af, m, p_sp, yaw_sp):
    """A small cascaded PD: position -> force -> attitude -> torque -> mixer (docs/control-law.md)."""
    ph = af.physical
    f = []
    for i in range(3):
        v_d = max(-2.0, min(2.0, 1.0 * (p_sp[i] - m.position_ned_m[i])))
        f.append(ph.m_kg * 2.0 * (v_d - m.velocity_ned_m_s[i]))
    f[2] = min(f[2] - ph.m_kg * G_M_S2, -0.2 * ph.m_kg * G_M_S2)
    phi, theta, psi = m.euler_rad
    s, c = math.sin(psi), math.cos(psi)
    phi_set = max(-0.5, min(0.5, s * f[0] / f[2] - c * f[1] / f[2]))
    theta_set = max(-0.5, min(0.5, c * f[0] / f[2] + s * f[1] / f[2]))
    e_yaw = (yaw_sp - psi + math.pi) % (2 * math.pi) - math.pi
    errors = (phi_set - phi, theta_set - theta, e_yaw)
    w_n = 0.8 / ph.tau_s                      # attitude bandwidth below the rotor lag
    gx, gy, gz = (I * (w_n * w_n * e - 2.0 * w_n * w)
                  for I, e, w in zip(ph.I_b_kg_m2, errors, m.body_rate_frd_rad_s))
    T = -f[2] / (math.cos(phi) * math.cos(theta))
    d, k = ph.delta_m, ph.Kt_m
    return (T / 4 + gy / (2 * d) - gz / (4 * k), T / 4 - gx / (2 * d) + gz / (4 * k),
            T / 4 - gy / (2 * d) - gz / (4 * k), T / 4 + gx / (2 * d) + gz / (4 * k))


def fly(af, effects: str, scenario: str, duration_s: float):
    """One flight; returns (wall seconds spent in the simulator, final position error)."""
    sim = Simulator(af, effects=effects, seed=1, start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -2.0))
    Ts = af.control.Ts_s
    wall = 0.0
    m = sim.measure()
    for k in range(round(duration_s / Ts)):
        p_sp, yaw_sp = setpoint(scenario, k * Ts)
        cmd = pd_thrusts(af, m, p_sp, yaw_sp)
        t0 = time.perf_counter()
        sim.advance(cmd, Ts)
        m = sim.measure()
        wall += time.perf_counter() - t0
    error = math.dist(sim.truth().position_ned_m, setpoint(scenario, duration_s - Ts)[0])
    return wall, error


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="simulated s per flight")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    print(f"kernel: {'numba' if NUMBA else 'plain Python'}; physics 1000 Hz; "
          f"{args.duration:g} s per flight, median of {args.repeats}")
    print(f"{'airframe':<12}{'scenario':<11}{'effects':<8}{'sim s / wall s':>15}"
          f"{'us / physics step':>19}{'final error m':>15}")
    for name in ("starmac", "hummingbird"):
        af = load_airframe(name)
        for scenario in ("hover", "manoeuvre"):
            for effects in ("none", "all"):
                fly(af, effects, scenario, 1.0)             # warm-up (JIT cache load)
                runs = [fly(af, effects, scenario, args.duration) for _ in range(args.repeats)]
                wall = statistics.median(w for w, _ in runs)
                print(f"{name:<12}{scenario:<11}{effects:<8}{args.duration / wall:>15.0f}"
                      f"{wall / (args.duration * 1000) * 1e6:>19.2f}{runs[0][1]:>15.3f}")


if __name__ == "__main__":
    main()
