"""The sector estimate (eq. 18) and Corollary 1."""

import numpy as np
import pytest

from autopilot.core.stability import Loop, SectorEstimate, Status, corollary1


def run(xs, ys, eps_min=1e-9, Ts=0.01, window_s=5.0):
    """Scalar signals on the first axis of a loop's 3-vectors."""
    est = SectorEstimate(Loop.POSITION, eps_min, Ts, window_s)
    for x, y in zip(xs, ys):
        est.update((float(x), 0.0, 0.0), (float(y), 0.0, 0.0))
    return est


def test_the_sums_are_the_inner_products_of_the_vectors():
    rng = np.random.default_rng(3)
    x, y = rng.normal(size=(50, 3)), rng.normal(size=(50, 3))
    est = SectorEstimate(Loop.VELOCITY, 1e-9, 0.01, 5.0)
    for xi, yi in zip(x, y):
        est.update(tuple(xi), tuple(yi))
    assert est.yx == pytest.approx(np.sum((y - y[0]) * x))
    assert est.xx == pytest.approx(np.sum(x * x))
    assert est.samples == 50


def sine(n=2000, Ts=0.01, w=2.0):
    return np.sin(w * Ts * np.arange(n))


@pytest.mark.parametrize("c", [0.5, 2.0, -3.0])
def test_static_gain_has_sector_coefficient_c(c):
    x = np.random.default_rng(0).normal(size=1000)
    x[0] = 0.0                                   # y(0) = 0 as Definition 3 assumes
    assert run(x, c * x).a == pytest.approx(c)


def test_passive_first_order_lag_is_inside_a_nonnegative_sector():
    rng = np.random.default_rng(2)
    x = rng.normal(size=5000)
    y, r = np.zeros_like(x), 0.01 / 0.2           # Ts / tau
    for i in range(1, len(x)):                    # backward Euler: a passive discrete lag
        y[i] = (y[i - 1] + r * x[i]) / (1.0 + r)
    a = run(x, y).a
    assert a is not None and a >= 0.0


def test_pure_delay_on_a_sinusoid_is_negative():
    Ts, w = 0.01, 2.0
    x = sine(Ts=Ts, w=w)
    delay = int(round(np.pi / w / Ts))            # half a period: y = -x
    y = np.concatenate([np.zeros(delay), x[:-delay]])
    a = run(x, y).a
    assert a < -0.5


def test_nothing_is_reported_before_eps_min_is_exceeded():
    est = run([1e-4] * 10, [0.0] * 10, eps_min=1.0)
    report = est.report(1.0)
    assert report.a is None and report.margin is None and report.status is Status.INSUFFICIENT_EXCITATION
    assert report.input_energy == pytest.approx(1e-7)


def test_y_is_measured_from_its_value_at_the_start():
    x = sine()
    assert run(x, x + 5.0).a == pytest.approx(1.0)


@pytest.mark.parametrize("k,a,status", [
    (1.0, 0.3, Status.SATISFIED),            # a >= 0: any k > 0
    (100.0, 0.0, Status.SATISFIED),
    (1.5, -0.62, Status.SATISFIED),          # k < -1/a = 1.61
    (1.7, -0.62, Status.VIOLATED),
    (0.0, 0.3, Status.VIOLATED),             # k must be positive
    (1.0, None, Status.INSUFFICIENT_EXCITATION),
])
def test_corollary1_verdict(k, a, status):
    assert corollary1(k, a) is status


def test_report_carries_bound_and_margin():
    x = sine()
    report = run(x, -0.5 * x).report(k=1.5)
    assert report.a == pytest.approx(-0.5)
    assert report.bound == pytest.approx(2.0)
    assert report.margin == pytest.approx(0.75)
    assert report.status is Status.SATISFIED
    assert run(x, -0.8 * x).report(k=1.5).status is Status.VIOLATED


def test_windowed_estimate_forgets_while_the_cumulative_one_remembers():
    x = sine(n=6000)
    y = np.concatenate([1.0 * x[:3000], -1.0 * x[3000:]])
    est = run(x, y, window_s=2.0)
    assert est.a == pytest.approx(0.0, abs=0.05)     # half of each
    assert est.a_windowed == pytest.approx(-1.0, abs=0.01)
