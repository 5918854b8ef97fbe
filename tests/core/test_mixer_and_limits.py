"""Mixer (inverse of eq. 14), sigma and sigma_c."""

import math

import numpy as np
import pytest

from autopilot.core.limits import sigma, sigma_c, wrap_pi
from autopilot.core.mixer import Mixer, allocation_matrix


@pytest.mark.parametrize("delta,Kt", [(0.3048, 0.47), (0.1715, 0.0245)])
def test_mixer_inverts_eq14_exactly(delta, Kt):
    mixer = Mixer(delta, Kt)
    M = allocation_matrix(delta, Kt)
    np.testing.assert_allclose(M @ mixer.inverse, np.eye(4), atol=1e-12)
    rng = np.random.default_rng(1)
    for _ in range(20):
        gamma, T = rng.normal(size=3), rng.uniform(1, 30)
        np.testing.assert_allclose(M @ mixer.mix(gamma, T), [*gamma, T], atol=1e-12)


def test_mixer_rotor_geometry_matches_the_paper():
    mixer = Mixer(0.3, 0.5)
    t = mixer.mix(np.array([0.0, 0.3, 0.0]), 4.0)   # positive pitch torque: front up, back down
    assert t[0] > t[1] == t[3] > t[2]
    t = mixer.mix(np.array([0.3, 0.0, 0.0]), 4.0)   # positive roll torque: left up, right down
    assert t[3] > t[0] == t[2] > t[1]


def test_a_nan_torque_reaches_every_rotor():
    assert all(math.isnan(t) for t in Mixer(0.3048, 0.47).mix((math.nan, 0.0, 0.0), 17.9))


def test_sigma_clamps_and_reports_which_rotors_saturated():
    clipped, saturated = sigma([-1.0, 2.0, 12.0, 9.8], 9.8)
    assert clipped == [0.0, 2.0, 9.8, 9.8]
    assert saturated == (True, False, True, False)
    clipped, saturated = sigma([math.nan, 0.0, -0.0, 9.9], 9.8)
    assert math.isnan(clipped[0]) and clipped[1:] == [0.0, -0.0, 9.8]
    assert saturated == (True, False, False, True)         # a NaN command is reported


@pytest.mark.parametrize("angle", [1.0, -1.0, 0.3, math.nan])
def test_sigma_c_is_min_max(angle):
    assert sigma_c(angle, 0.7) == pytest.approx(min(max(angle, -0.7), 0.7), nan_ok=True)


@pytest.mark.parametrize("angle,expected", [(1.0, np.pi / 4), (-1.0, -np.pi / 4), (0.3, 0.3)])
def test_sigma_c_clamps_to_the_tilt_limit(angle, expected):
    assert sigma_c(angle, np.pi / 4) == pytest.approx(expected)


@pytest.mark.parametrize("angle", [0.0, 3.0, -3.0, 7.0, -7.0, 100.0])
def test_wrap_pi(angle):
    wrapped = wrap_pi(angle)
    assert -np.pi <= wrapped < np.pi
    assert np.sin(wrapped) == pytest.approx(np.sin(angle)) and np.cos(wrapped) == pytest.approx(np.cos(angle))


def test_mixer_refuses_a_singular_geometry():
    with pytest.raises(ValueError, match="not invertible"):
        Mixer(0.3, 0.0)
