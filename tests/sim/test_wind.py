"""Wind: it drags the vehicle through the aero effects; the gusts are seeded."""

from __future__ import annotations

import numpy as np
import pytest

from sim import Simulator, Wind

from .helpers import hover_thrust_N

STEADY = Wind(mean_ned_m_s=(2.0, 1.0, 0.0), gust_std_ned_m_s=(0.0, 0.0, 0.0))


def _drift_after(airframe, effects, seconds=1.0, wind=STEADY):
    T = hover_thrust_N(airframe)
    sim = Simulator(airframe, effects=effects, wind=wind, start_hovering=True,
                    initial_position_ned_m=(0.0, 0.0, -20.0))
    sim.advance((T,) * 4, seconds)
    return np.array(sim.truth().position_ned_m) - (0.0, 0.0, -20.0)


def test_constant_wind_drags_a_hovering_vehicle_downwind(airframe):
    """GIVEN hover thrust, drag on and a steady 2.2 m/s wind WHEN 1 s passes
    THEN the vehicle has moved downwind (along the wind, > 5 cm)."""
    drift = _drift_after(airframe, "drag,wind")
    wind_hat = np.array(STEADY.mean_ned_m_s) / np.linalg.norm(STEADY.mean_ned_m_s)
    along = float(drift[:2] @ wind_hat[:2])
    assert along > 0.05
    assert along > 0.95 * np.linalg.norm(drift[:2])


def test_wind_acts_only_through_the_aero_effects(airframe):
    """GIVEN wind but neither drag nor flapping THEN hovering stays put."""
    assert np.allclose(_drift_after(airframe, "wind"), 0.0, atol=1e-9)


def _wind_sequence(seed, n=300):
    sim = Simulator("hummingbird", effects="wind", seed=seed)   # landed: cheap
    out = []
    for _ in range(n):
        sim.advance((0.0,) * 4, 0.01)
        out.append(sim.wind_ned_m_s)
    return np.array(out)


def test_same_seed_same_gusts_different_seed_different_gusts():
    a, b, c = _wind_sequence(3), _wind_sequence(3), _wind_sequence(4)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.all(np.diff(a, axis=0) != 0.0)   # the gust changes every physics step


def test_gust_statistics_match_the_wind_model():
    """GIVEN 400 s of gusts (tau = 2 s) THEN mean and standard deviation per axis match
    Wind() within the sampling error of ~200 correlation times."""
    wind = Wind()
    sim = Simulator("starmac", effects="wind", seed=11, physics_rate_hz=100.0)
    samples = []
    for _ in range(4000):
        sim.advance((0.0,) * 4, 0.1)
        samples.append(sim.wind_ned_m_s)
    samples = np.array(samples)
    std = np.array(wind.gust_std_ned_m_s)
    assert np.allclose(samples.mean(axis=0), wind.mean_ned_m_s, atol=0.3 * std.max())
    assert np.allclose(samples.std(axis=0), std, rtol=0.25)


def test_wind_is_zero_when_the_effect_is_off():
    sim = Simulator("starmac", effects="drag")
    assert sim.wind_ned_m_s == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("bad", [dict(gust_tau_s=0.0), dict(gust_std_ned_m_s=(-1.0, 0.0, 0.0)),
                                 dict(mean_ned_m_s=(1.0, 2.0))])
def test_invalid_wind_is_refused(bad):
    with pytest.raises(ValueError, match="Wind"):
        Wind(**bad)
