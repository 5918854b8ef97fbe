"""The SITL tests' bounds on the estimate (tests/estimate_bounds.py) against the sensor models:
a long run of the receiver model as the simulator samples it, and the reset that replays it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim.measurement import YP, YQ
from sim.sensors import Sensors
from tests.estimate_bounds import (ESTIMATE_H_M, ESTIMATE_V_M, SEED, WINDOW_S, receiver_error_max,
                                   receiver_error_quantiles)

TS_S = 0.01                                 # the Hummingbird's control period
TRUTH_NED_M = (12.0, -7.0, -3.0)           # anywhere: the error does not depend on it


def fixes(sensors: Sensors, start_s: float, duration_s: float) -> np.ndarray:
    """Each fix's position minus the truth (m), as the simulator samples the sensors: every
    control step, the truth held at TRUTH_NED_M, the fixes delivered after their latency."""
    y = [0.0] * 64
    y[YP:YP + 3] = TRUTH_NED_M
    y[YQ] = 1.0                             # level
    errors = []
    for k in range(round(duration_s / TS_S)):
        gps = sensors.sample(start_s + k * TS_S, y).gps
        if gps is not None:
            errors.append(np.subtract(gps.position_ned_m, TRUTH_NED_M))
    return np.array(errors)


def test_the_bounds_are_the_receivers_largest_error_over_the_window():
    """A run of the receiver over the whole window, through Sensors.sample at the control rate:
    its largest horizontal and vertical errors are the bounds (rounded up to the centimetre)."""
    e = fixes(Sensors(seed=SEED, imu_period_s=TS_S), 0.0, WINDOW_S)
    assert len(e) == pytest.approx(WINDOW_S * 5.0, abs=2)          # 5 Hz
    h, v = np.hypot(e[:, 0], e[:, 1]).max(), np.abs(e[:, 2]).max()
    assert h <= ESTIMATE_H_M < h + 0.01 and v <= ESTIMATE_V_M < v + 0.01
    assert (h, v) == pytest.approx(receiver_error_max(), abs=1e-9)
    # what the old 200-s constants (0.9 m, 1.2 m) missed: the error keeps wandering after 200 s
    assert receiver_error_max(SEED, 200.0)[0] < 0.9 < h


def test_a_reset_replays_the_receivers_error_from_the_seed():
    """After Sensors.restart (the world's reset) the receiver's error is the fresh start's,
    fix by fix, whatever ran before: the bounds hold for a shared vehicle's every test."""
    fresh = fixes(Sensors(seed=SEED, imu_period_s=TS_S), 0.0, 60.0)
    reused = Sensors(seed=SEED, imu_period_s=TS_S)
    before = fixes(reused, 0.0, 123.45)
    reused.restart()
    after = fixes(reused, 123.45, 60.0)
    assert not np.allclose(before[-len(fresh):], fresh)
    np.testing.assert_array_equal(after, fresh)


def test_the_seeds_spread_is_what_a_bound_for_any_seed_would_need():
    """The model's own quantiles over 200 seeds (docs/testing.md): the 50 % quantile of the
    largest horizontal error over the window is near the random-walk figure sigma sqrt(2 T /
    tau) x 1.8, and the 99 % quantile is far above seed 0's: a fixed seed is what makes the
    bounds tight."""
    sigma_t = 2.5 / math.sqrt(2.0 * math.log(2.0)) * math.sqrt(1.0 - math.exp(-2.0 * WINDOW_S / 3600.0))
    h50, v50 = receiver_error_quantiles(0.5, range(200))
    h99, v99 = receiver_error_quantiles(0.99, range(200))
    assert 1.4 * sigma_t < h50 < 2.4 * sigma_t and 1.5 * sigma_t < v50 < 3.5 * sigma_t
    assert h99 > 1.5 * ESTIMATE_H_M and v99 > 2.0 * ESTIMATE_V_M
