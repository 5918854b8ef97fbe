"""Setpoint conditioning: rate limiter, critically damped filter, yaw filter."""

import math

import numpy as np
import pytest

from autopilot.core.conditioning import RateLimiter, SecondOrderFilter, SetpointConditioner, YawFilter


@pytest.mark.parametrize("target", [(10.0, 0.0, 0.0), (3.0, -4.0, 12.0), (-0.5, 0.2, -7.0)])
def test_rate_limiter_never_exceeds_v_max_and_keeps_the_straight_line(target):
    v_max, Ts = 3.0, 0.02
    limiter = RateLimiter(v_max, Ts, initial=(0.0, 0.0, 0.0))
    direction = np.array(target) / np.linalg.norm(target)
    previous = np.array(limiter.value)
    for _ in range(2000):
        value = np.array(limiter.update(target))
        speed = np.linalg.norm(value - previous) / Ts
        assert speed <= v_max * (1 + 1e-12)
        # on the segment from the start to the target
        assert np.linalg.norm(np.cross(value, direction)) < 1e-9
        previous = value
    assert limiter.value == pytest.approx(target)


def test_rate_limiter_speed_of_one_step_overrides_its_own_and_keeps_it():
    limiter = RateLimiter(2.0, 0.01, initial=(0.0, 0.0, 0.0))
    assert limiter.update((100.0, 0.0, 0.0), v_max_m_s=0.5)[0] == pytest.approx(0.005)
    assert limiter.update((100.0, 0.0, 0.0))[0] == pytest.approx(0.025)
    limiter.set_speed(1.0)
    assert limiter.update((100.0, 0.0, 0.0))[0] == pytest.approx(0.035)


def test_rate_limiter_moves_at_exactly_v_max_far_from_the_target():
    limiter = RateLimiter(2.0, 0.01, initial=(0.0, 0.0, 0.0))
    for _ in range(100):
        limiter.update((100.0, 0.0, 0.0))
    assert limiter.value[0] == pytest.approx(2.0)


@pytest.mark.parametrize("w_f", [0.5, 3.0, 20.0])
@pytest.mark.parametrize("Ts", [0.01, 0.02])
def test_second_order_filter_does_not_overshoot_a_step_and_settles(w_f, Ts):
    f = SecondOrderFilter(w_f, Ts, initial=0.0)
    out = np.array([f.update(1.0) for _ in range(int(20 / (w_f * Ts)))])
    assert out.max() <= 1.0 + 1e-12
    assert np.all(np.diff(out) >= -1e-12)          # monotone
    assert out[-1] == pytest.approx(1.0, abs=1e-6)
    # critically damped: 1 - (1 + w t) e^{-w t} at the samples (exact ZOH discretisation)
    t = Ts * np.arange(1, len(out) + 1)
    np.testing.assert_allclose(out, 1 - (1 + w_f * t) * np.exp(-w_f * t), atol=1e-12)


def test_yaw_filter_takes_the_short_way_around():
    f = YawFilter(3.0, 0.02, initial_rad=math.radians(170))
    seen = [f.update(math.radians(-170)) for _ in range(500)]
    # from 170 deg to -170 deg through 180, never through 0
    assert all(abs(psi) > math.radians(160) for psi in seen)
    assert seen[-1] == pytest.approx(math.radians(-170), abs=1e-6)
    assert all(-math.pi <= psi < math.pi for psi in seen)


def test_conditioner_limits_then_filters():
    c = SetpointConditioner(3.0, 3.0, 3.0, 0.02, (0.0, 0.0, -1.0), 0.0)
    positions = np.array([c.update_position((2.0, 0.0, -1.0)) for _ in range(1000)])
    speeds = np.diff(positions[:, 0]) / 0.02
    assert speeds.max() <= 3.0
    assert positions[:, 0].max() <= 2.0 + 1e-12
    assert positions[-1] == pytest.approx([2.0, 0.0, -1.0], abs=1e-6)
    assert c.zeta_d_ned_m == tuple(positions[-1])
    c.hold_position((5.0, 1.0, -2.0))                   # at rest on the vehicle
    assert c.update_position((5.0, 1.0, -2.0)) == (5.0, 1.0, -2.0)


@pytest.mark.parametrize("w_f_rad_s, Ts_s", [(2.0, 0.02), (5.0, 0.01), (0.3, 0.05), (40.0, 0.02)])
def test_the_filters_closed_form_is_scipys_zoh_discretisation(w_f_rad_s, Ts_s):
    """SecondOrderFilter's coefficients written out equal scipy.signal.cont2discrete's ZOH of
    w^2 / (s + w)^2 (a matrix exponential) to its rounding."""
    from scipy.signal import cont2discrete

    w = w_f_rad_s
    A = np.array([[0.0, 1.0], [-w ** 2, -2.0 * w]])
    B = np.array([[0.0], [w ** 2]])
    Ad, Bd, *_ = cont2discrete((A, B, np.eye(2), np.zeros((2, 1))), Ts_s, method="zoh")
    np.testing.assert_allclose(SecondOrderFilter(w, Ts_s, 0.0)._coefficients,
                               [*Ad.ravel(), *Bd[:, 0]], rtol=1e-11, atol=1e-15)
