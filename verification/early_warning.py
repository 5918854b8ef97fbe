"""Is the sector monitor an early warning? The measurement behind the stability failsafe.

Each scenario flies the same setpoints twice in one process (autopilot.core against sim,
as ``sectorpilot verify`` does): once as is (the *nominal* flight) and once with a change
at ``EVENT_S``: a motor that gives half its thrust (FAILURE_TYPE WRONG), a gust (the mean
wind steps to 8 m/s for 3 s, with the flapping and drag effects that make wind act), or a
bad gain set with the gain guard off (k_eta tripled). For every loop it records when the
*windowed* sector coefficient (the one SEC_FS_T watches) first violates Corollary 1
(margin -k a_w >= 1) and stays violated for ``hold_s``, for the default window
(SEC_WINDOW, 10 s) and a short one (1 s), and when the faulty flight's true position
first departs from the nominal one by 0.5 m and by 2 m (NAV_ACC_RAD). A warning counts
only if the same loop does not also flag in the nominal flight (a false alarm).

    .venv/bin/python -m verification.early_warning [--out docs/figures/early-warning]

prints the table of docs/failsafes.md ("The stability failsafe: an early warning?") and
writes one figure per scenario.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from airframes import load_airframe
from autopilot.core import FlightController, Loop, PositionSetpoint, StabilityMonitor
from autopilot.flights import start_at_hover
from autopilot.params import ParamStore
from sim import Simulator, Wind
from sim.measurement import Y_POSITION

from .run import vehicle_state

EVENT_S = 20.0
DURATION_S = 40.0
WINDOWS_S = (10.0, 1.0)
HOLD_S = 1.0
"""A short hold, for comparison with the failsafe's own SEC_FS_T (its default, below)."""
TOLERANCES_M = (0.5, 2.0)
SEC_FS_T_S = float(ParamStore(load_airframe("starmac")).definition("SEC_FS_T").default)
"""SEC_FS_T's default: how long the stability failsafe waits (autopilot/params/definitions.py)."""
SCENARIOS = ("motor WRONG", "gust", "bad gains")
GAIN_FACTOR = 3.0
"""The bad gain set: k_eta times this (an attitude loop that rings and grows)."""


def setpoint(t_s: float) -> np.ndarray:
    """Hover at 5 m, then a 1 m step north at 5 s (excitation before the event), held."""
    return np.array([1.0 if t_s >= 5.0 else 0.0, 0.0, -5.0])


@dataclass
class Flight:
    t_s: list[float] = field(default_factory=list)
    position: list[list[float]] = field(default_factory=list)
    margins: dict[float, list[tuple[float, ...]]] = field(default_factory=dict)   # window -> per step
    diverged_s: float | None = None


def fly(airframe_name: str, scenario: str | None) -> Flight:
    """One flight; ``scenario`` None is the nominal one."""
    af = load_airframe(airframe_name)
    params = ParamStore(af)
    config = params.controller_config()
    Ts = config.Ts_s
    effects = frozenset({"flapping", "drag", "wind"}) if scenario == "gust" else frozenset()
    calm = Wind(mean_ned_m_s=(0.0, 0.0, 0.0), gust_std_ned_m_s=(0.0, 0.0, 0.0))
    sim = Simulator(af, effects=effects, initial_position_ned_m=(0.0, 0.0, -5.0),
                    start_hovering=True, wind=calm)
    fc = FlightController(config, zeta0_ned_m=(0.0, 0.0, -5.0))
    eps, _ = params.monitor_settings()
    monitors = {w: StabilityMonitor(Ts, eps, w) for w in WINDOWS_S}
    start_at_hover(fc, monitors[WINDOWS_S[0]], vehicle_state(sim.measured_signals()[0]))
    for m in monitors.values():
        m.reset()
    flight = Flight(margins={w: [] for w in WINDOWS_S})
    for k in range(int(round(DURATION_S / Ts))):
        t = k * Ts
        _world_change(scenario, t, Ts, sim, fc, config)
        out = fc.step(vehicle_state(sim.measured_signals()[0]), PositionSetpoint(setpoint(t), 0.0))
        sim.advance(out.thrust_cmd_N, Ts)
        position = sim.true_signals()[0][Y_POSITION]
        flight.t_s.append(t + Ts)
        flight.position.append(list(position))
        gains = fc.gains
        for w, m in monitors.items():
            m.update(out.signals)
            flight.margins[w].append(tuple(_windowed_margin(m, loop, gains[loop]) for loop in Loop))
        if not math.dist(position, setpoint(t)) < 50.0:
            flight.diverged_s = t + Ts
            break
    return flight


def _world_change(scenario, t, Ts, sim, fc, config) -> None:
    at = lambda s: abs(t - s) < Ts / 2          # noqa: E731
    if scenario == "motor WRONG" and at(EVENT_S):
        sim.motor_gain = (0.5, 1.0, 1.0, 1.0)
    elif scenario == "gust" and at(EVENT_S):
        sim.set_mean_wind((8.0, 0.0, 0.0))
    elif scenario == "gust" and at(EVENT_S + 3.0):
        sim.set_mean_wind((0.0, 0.0, 0.0))
    elif scenario == "bad gains" and at(EVENT_S):
        fc.configure(config.with_values(k_eta=config.k_eta * GAIN_FACTOR))


def _windowed_margin(monitor: StabilityMonitor, loop: Loop, k: float) -> float:
    a_w = monitor.loops[loop].a_windowed
    return math.nan if a_w is None else -k * a_w


def first_violation(flight: Flight, window_s: float, loop: Loop, after_s: float,
                    hold_s: float = HOLD_S) -> float | None:
    """The first time after ``after_s`` the windowed margin of ``loop`` is >= 1 and stays so
    for ``hold_s`` (when the failsafe would act: its start plus ``hold_s``)."""
    since = None
    for t, margins in zip(flight.t_s, flight.margins[window_s]):
        if t < after_s:
            continue
        if margins[loop] >= 1.0:
            since = t if since is None else since
            if t - since >= hold_s:
                return t
        else:
            since = None
    return None


def departure(faulty: Flight, nominal: Flight, tolerance_m: float) -> float | None:
    """The first time the faulty flight is ``tolerance_m`` from where the nominal one is."""
    for t, p, q in zip(faulty.t_s, faulty.position, nominal.position):
        if t >= EVENT_S and math.dist(p, q) > tolerance_m:
            return t
    if faulty.diverged_s is not None:
        return faulty.diverged_s
    return None


@dataclass(frozen=True)
class Row:
    airframe: str
    scenario: str
    warning_s: dict[tuple[float, float], tuple[str, float] | None]   # (window, hold) -> (loop, s after)
    false_alarm: dict[float, list[str]]                # window -> loops flagging in the nominal flight
    departure_s: dict[float, float | None]              # tolerance -> time after the event


def measure(airframe_name: str, scenario: str, nominal: Flight | None = None) -> Row:
    nominal = nominal or fly(airframe_name, None)
    faulty = fly(airframe_name, scenario)
    warning, false_alarm = {}, {}
    for w in WINDOWS_S:
        alarms = [loop.name.lower() for loop in Loop if first_violation(nominal, w, loop, EVENT_S, 0.0)]
        false_alarm[w] = alarms
        for hold in (0.0, HOLD_S, SEC_FS_T_S):
            candidates = [(first_violation(faulty, w, loop, EVENT_S, hold), loop) for loop in Loop
                          if loop.name.lower() not in alarms]
            hits = sorted((t, loop) for t, loop in candidates if t is not None)
            warning[(w, hold)] = (hits[0][1].name.lower(), hits[0][0] - EVENT_S) if hits else None
    departs = {}
    for tol in TOLERANCES_M:
        d = departure(faulty, nominal, tol)
        departs[tol] = None if d is None else d - EVENT_S
    return Row(airframe_name, scenario, warning, false_alarm, departs)


def _fmt(value) -> str:
    if value is None:
        return "never"
    if isinstance(value, tuple):
        return f"{value[1]:.2f} s ({value[0].replace('_', ' ')})"
    return f"{value:.2f} s"


def _warn(r: Row, window_s: float) -> str:
    onset = r.warning_s[(window_s, 0.0)]
    if onset is None:
        return "never"
    held = [r.warning_s[(window_s, h)] for h in (HOLD_S, SEC_FS_T_S)]
    return f"{onset[1]:.2f} / " + " / ".join("never" if h is None else f"{h[1]:.2f}" for h in held) + \
        f" s ({onset[0].replace('_', ' ')})"


def table(rows: list[Row]) -> str:
    held = f"onset / held {HOLD_S:g} s / held {SEC_FS_T_S:g} s"
    head = (f"| airframe | scenario | window 10 s: {held} | window 1 s: {held} | "
            "0.5 m off the nominal path | 2 m off | loops violated in the nominal flight (10 s / 1 s) |")
    lines = [head, "|" + "---|" * 7]
    for r in rows:
        fa = " / ".join(", ".join(r.false_alarm[w]) or "none" for w in WINDOWS_S)
        lines.append(f"| {r.airframe} | {r.scenario} | {_warn(r, 10.0)} | {_warn(r, 1.0)} | "
                     f"{_fmt(r.departure_s[0.5])} | {_fmt(r.departure_s[2.0])} | {fa} |")
    return "\n".join(lines)


def figure(airframe_name: str, scenario: str, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    nominal, faulty = fly(airframe_name, None), fly(airframe_name, scenario)
    n = min(len(nominal.t_s), len(faulty.t_s))
    t = np.array(faulty.t_s[:n])
    off = np.linalg.norm(np.array(faulty.position[:n]) - np.array(nominal.position[:n]), axis=1)
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    for loop in Loop:
        ax1.plot(t, [m[loop] for m in faulty.margins[1.0][:n]], label=loop.name.lower().replace("_", " "))
    ax1.axhline(1.0, color="k", lw=0.8, ls="--")
    ax1.axvline(EVENT_S, color="r", lw=0.8)
    ax1.set_ylabel("windowed margin -k a_w\n(window 1 s)")
    ax1.set_ylim(-2, 4)
    ax1.legend(fontsize=8, ncol=2)
    ax2.plot(t, off, color="C3")
    for tol in TOLERANCES_M:
        ax2.axhline(tol, color="k", lw=0.8, ls=":")
    ax2.axvline(EVENT_S, color="r", lw=0.8)
    ax2.set_ylabel("distance from the\nnominal flight (m)")
    ax2.set_xlabel("t (s)")
    ax1.set_title(f"{airframe_name}: {scenario} at {EVENT_S:g} s")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=90)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", type=Path, help="write one figure per scenario here")
    args = p.parse_args(argv)
    rows = []
    for name in ("starmac", "hummingbird"):
        nominal = fly(name, None)
        rows += [measure(name, scenario, nominal) for scenario in SCENARIOS]
    print(table(rows))
    if args.out:
        for name in ("starmac", "hummingbird"):
            for scenario in SCENARIOS:
                figure(name, scenario, args.out / f"{name}-{scenario.replace(' ', '-').lower()}.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
