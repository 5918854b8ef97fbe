"""Scripted setpoint flights: the paper's, a high-frequency one, or a user's CSV.

Flown in process by `sectorpilot verify` and over MAVLink by `python -m autopilot
--flight`, keyed on simulation time so that both fly exactly the same setpoints.

A flight gives the raw setpoint zeta_s(t), psi_s(t); the controller's
conditioning (rate limiter and filter) applies as usual.
"""

from __future__ import annotations

import bisect
import csv
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Callable

import numpy as np

if TYPE_CHECKING:
    from .core import FlightController, StabilityMonitor, VehicleState

CSV_COLUMNS = ("t", "north", "east", "down", "yaw")


class FlightError(ValueError):
    """A flight that cannot be flown (bad file), with the reason."""


@dataclass(frozen=True)
class Flight:
    name: str
    duration_s: float
    start_ned_m: tuple[float, float, float]
    start_yaw_rad: float
    setpoint: Callable[[float], tuple[np.ndarray, float]]   # t -> (zeta_s_ned_m, psi_s_rad)
    description: str = ""


def start_at_hover(controller: FlightController, monitor: StabilityMonitor, state: VehicleState) -> None:
    """Start a scripted flight airborne at ``state``, hovering: the controller reset there with
    the lead compensator in steady state at its model's hover thrust m g / 4 per rotor, the
    sector monitor emptied. `python -m autopilot --flight` (:class:`autopilot.vehicle.Vehicle`)
    and `sectorpilot verify` (:func:`verification.run.run_verification`) both start this way."""
    controller.reset(state, rotor_thrust_N=controller.config.hover_thrust_N / 4)
    monitor.reset()


def _steps(times: list[float], points: list[tuple[float, float, float]],
           yaws: list[float] | None = None) -> Callable[[float], tuple[np.ndarray, float]]:
    """Piecewise-constant setpoints: row i holds from times[i] to times[i+1]."""
    arrays = [np.array(p, dtype=float) for p in points]

    def setpoint(t: float) -> tuple[np.ndarray, float]:
        i = max(bisect.bisect_right(times, t) - 1, 0)
        return arrays[i], (yaws[i] if yaws is not None else 0.0)
    return setpoint


def paper_flight() -> Flight:
    """The reference flight: hover at (0, 0, -1), four steps, yaw pi sin(0.03125 t), 201 s."""
    steps = _steps([0.0, 10.0, 50.0, 90.0, 130.0],
                   [(0, 0, -1), (2, 0, -1), (2, 2, -2), (0, 2, -1), (0, 0, -1)])

    def setpoint(t: float) -> tuple[np.ndarray, float]:
        return steps(t)[0], math.pi * math.sin(0.03125 * t)
    return Flight("paper", 201.0, (0.0, 0.0, -1.0), 0.0, setpoint,
                  "steps to (2,0,-1) at 10 s, (2,2,-2) at 50 s, (0,2,-1) at 90 s, (0,0,-1) at 130 s; "
                  "yaw pi sin(0.03125 t)")


HIFREQ_W_RAD_S = 0.6
HIFREQ_RADIUS_M = 1.0
HIFREQ_START_S = 5.0


def hifreq_flight() -> Flight:
    """Faster setpoint content: a 1 m circle flown at 0.6 rad/s (a 10.5 s period), 60 s.

    The paper's steps are held for 40 s; here the setpoint keeps moving near
    the position loop's resonance. For an under-damped position loop (STARMAC:
    damping ratio 0.30) the closed loop's frequency response H has Re H > 1
    there, which is exactly when a < -1/k_zeta: Corollary 1 is violated while
    the vehicle follows the circle without trouble. See docs/verification.md.
    """
    w, r = HIFREQ_W_RAD_S, HIFREQ_RADIUS_M

    def setpoint(t: float) -> tuple[np.ndarray, float]:
        if t < HIFREQ_START_S:
            return np.array([0.0, 0.0, -1.0]), 0.0
        phase = w * (t - HIFREQ_START_S)
        return np.array([r * math.sin(phase), r * (1.0 - math.cos(phase)), -1.0]), 0.0
    return Flight("hifreq", HIFREQ_START_S + 60.0, (0.0, 0.0, -1.0), 0.0, setpoint,
                  f"a {r:g} m circle at {w:g} rad/s from {HIFREQ_START_S:g} s to "
                  f"{HIFREQ_START_S + 60:g} s")


BUILTIN_FLIGHTS = {"paper": paper_flight, "hifreq": hifreq_flight}


def load_flight(spec: str | Path) -> Flight:
    """A built-in flight by name, or a CSV of ``t,north,east,down,yaw`` rows.

    CSV: t in seconds from 0, strictly increasing; north, east, down in metres
    from the origin (NED); yaw in degrees. Each row's setpoint holds until the
    next row; the flight starts hovering at the first row's setpoint and ends
    at the last row's t.
    """
    if str(spec) in BUILTIN_FLIGHTS:
        return BUILTIN_FLIGHTS[str(spec)]()
    path = Path(spec)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise FlightError(f"{spec}: no such flight file (built-in flights: "
                          f"{', '.join(BUILTIN_FLIGHTS)})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise FlightError(f"{spec}: cannot read flight file: {exc}") from None
    times, points, yaws = parse_setpoint_csv(text, str(path))
    return Flight(path.stem, times[-1], points[0], yaws[0], _steps(times, points, yaws),
                  f"{len(times)} setpoints from {path.name}")


def parse_setpoint_csv(text: str, source: str = "<csv>"
                       ) -> tuple[list[float], list[tuple[float, float, float]], list[float]]:
    """Rows of ``t,north,east,down,yaw`` (yaw in degrees) -> times, NED points, yaws in rad."""
    times, rows = parse_timed_csv(text, CSV_COLUMNS[1:], source)
    return times, [(n, e, d) for n, e, d, _ in rows], [math.radians(yaw) for *_, yaw in rows]


def parse_timed_csv(text: str, columns: tuple[str, ...], source: str = "<csv>"
                    ) -> tuple[list[float], list[tuple[float, ...]]]:
    """Rows of ``t`` and ``columns`` -> times and the rows' values (in ``columns`` order).

    Every value a finite number, t from 0 or later and strictly increasing, at least two rows
    (the last one marks the end); anything else is a FlightError naming the line."""
    expected = ("t", *columns)
    reader = csv.DictReader(text.splitlines())
    header = [h.strip() for h in (reader.fieldnames or [])]
    missing = [c for c in expected if c not in header]
    if missing:
        raise FlightError(f"{source}: missing column(s) {', '.join(missing)} "
                          f"(expected a header {','.join(expected)})")
    reader.fieldnames = header
    times, rows = [], []
    for line, row in enumerate(reader, start=2):
        values = {}
        for c in expected:
            raw = (row.get(c) or "").strip()
            try:
                values[c] = float(raw)
            except ValueError:
                raise FlightError(f"{source}: line {line}: {c} is not a number: {raw!r}") from None
            if not math.isfinite(values[c]):
                raise FlightError(f"{source}: line {line}: {c} is not finite: {raw!r}")
        if times and values["t"] <= times[-1]:
            raise FlightError(f"{source}: line {line}: times must increase "
                              f"(t = {values['t']:g} after {times[-1]:g})")
        if not times and values["t"] < 0.0:
            raise FlightError(f"{source}: line {line}: t must start at 0 or later")
        times.append(values["t"])
        rows.append(tuple(values[c] for c in columns))
    if len(times) < 2:
        raise FlightError(f"{source}: needs at least two rows (the last one marks the end)")
    return times, rows
