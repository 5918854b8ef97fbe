"""How far the estimate may be from the truth in a SITL test: bounds from the sensor models.

A SITL vehicle flies its estimate (the EKF on the simulated sensors, the default), so a true
position differs from where the vehicle thinks it is by the estimate's error, and the
estimate follows the GPS receiver's slowly wandering position error (``sim.sensors.Gps``: a
first-order Gauss-Markov process per axis, stationary sigma 2.12 m horizontally per axis and
4.25 m vertically, time constant 3600 s, starting at 0). A test that asserts a true position
against a setpoint adds that error.

The bound is not a statistical quantile: the fixtures fly seed 0, and the receiver's error is
then one fixed sequence in simulation time, counted from the start or from a reset (a reset
replays the sensors' random streams from the seed, ``sim.sensors.Sensors.restart``). So the
bound is that sequence's own largest excursion over the first :data:`WINDOW_S` seconds,
computed here by running the receiver model itself; it holds for any flight that asserts
within that window, however the machine's load stretches the flight in simulation time.

For comparison (docs/testing.md), :func:`receiver_error_quantiles` gives the model's quantiles
over seeds: the 99.9 % quantile of the largest horizontal error over 600 s is about 4.5 m,
vertically about 8 m; a bound that had to hold for any seed would be that wide.
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

SEED = 0
"""The simulator's seed of every SITL the tests start (``SitlOptions.seed``)."""

WINDOW_S = 600.0
"""Simulation seconds after a start or a reset within which a test's assertions fall: 60 s
of wall time at --speed 10, twice what a SITL test may take (docs/testing.md)."""


def _receiver_errors(seed: int, duration_s: float) -> np.ndarray:
    """The receiver's position error (N, E, D; m) at each fix of its first ``duration_s``
    seconds, from :class:`sim.sensors.Sensors` with ``seed`` as the simulator builds it."""
    from sim.sensors import Sensors

    sensors = Sensors(seed=seed)
    gps = sensors.gps
    period_us = round(1e6 / gps._p.rate_hz)
    y = [0.0] * 64
    errors = []
    for k in range(int(duration_s * 1e6 // period_us) + 1):
        gps.sample(k * period_us, y)
        errors.append(gps.position_error_ned_m)
    return np.array(errors)


@lru_cache(maxsize=None)
def receiver_error_max(seed: int = SEED, duration_s: float = WINDOW_S) -> tuple[float, float]:
    """(horizontal, vertical) largest receiver error (m) over the first ``duration_s`` seconds."""
    e = _receiver_errors(seed, duration_s)
    return float(np.hypot(e[:, 0], e[:, 1]).max()), float(np.abs(e[:, 2]).max())


@lru_cache(maxsize=None)
def receiver_error_spread(seed: int = SEED, duration_s: float = WINDOW_S) -> tuple[float, float]:
    """(horizontal, vertical) largest change (m) of the receiver's error between any two fixes
    of its first ``duration_s`` seconds: how far apart two estimates of one true point can be
    (home set at arming and the landing there, a hover before and after a manoeuvre)."""
    e = _receiver_errors(seed, duration_s)
    h = e[:, :2]
    diameter = max(float(np.sqrt(((h[i:i + 500, None, :] - h[None, :, :]) ** 2).sum(axis=-1)).max())
                   for i in range(0, len(h), 500))
    return diameter, float(e[:, 2].max() - e[:, 2].min())


def receiver_error_quantiles(q: float, seeds: range, duration_s: float = WINDOW_S) -> tuple[float, float]:
    """The ``q`` quantile over ``seeds`` of :func:`receiver_error_max` (the model's spread)."""
    maxima = np.array([receiver_error_max(s, duration_s) for s in seeds])
    return float(np.quantile(maxima[:, 0], q)), float(np.quantile(maxima[:, 1], q))


def _rounded_up(value: float) -> float:
    return math.ceil(value * 100.0) / 100.0


def estimate_bound(seed: int = SEED) -> tuple[float, float]:
    """(horizontal, vertical) bound (m, rounded up to the centimetre) on the estimate's error
    for a vehicle whose sensors have ``seed``: a fleet's vehicle k has seed ``SEED + k``."""
    h, v = receiver_error_max(seed)
    return _rounded_up(h), _rounded_up(v)


ESTIMATE_H_M, ESTIMATE_V_M = estimate_bound(SEED)
"""The receiver's largest horizontal and vertical error over :data:`WINDOW_S` for seed 0
(1.70 m and 1.67 m): how far the truth is from a point given in the local frame, whose origin
is where the first fix put it (tests/test_estimate_bounds.py recomputes them and checks that
a reset replays them)."""

ESTIMATE_SPREAD_H_M, ESTIMATE_SPREAD_V_M = (_rounded_up(v) for v in receiver_error_spread(SEED))
"""The receiver's largest change of error over :data:`WINDOW_S` for seed 0 (1.98 m and
2.77 m): how far the truth is from where the vehicle was when its estimate is back at the
same point, such as home, which PX4 sets at arming (a Return lands at the home estimated
then; the relative altitude is the estimate's height over that home)."""
