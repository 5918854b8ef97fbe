"""Free flight: the hover equilibrium and free fall."""

from __future__ import annotations

import numpy as np
import pytest

from airframes import G_M_S2
from sim import Simulator

from .helpers import hover_thrust_N


@pytest.mark.parametrize("effects", ["none", "flapping,drag"])
def test_hover_thrust_is_an_equilibrium(airframe, effects):
    """GIVEN start_hovering at 10 m WHEN commanding m g / 4 per rotor for 10 s
    THEN the vehicle stays put (1e-9 m, 1e-12 rad) and feels exactly its weight."""
    T = hover_thrust_N(airframe)
    sim = Simulator(airframe, effects=effects, start_hovering=True,
                    initial_position_ned_m=(1.0, -2.0, -10.0), initial_yaw_rad=0.7)
    start = sim.truth()
    assert start.landed is False and sim.state.thrust_N == (T,) * 4
    for _ in range(500):
        sim.advance((T,) * 4, airframe.control.Ts_s)
    end = sim.truth()
    assert end.time_s == pytest.approx(500 * airframe.control.Ts_s, abs=1e-12)
    assert np.allclose(end.position_ned_m, start.position_ned_m, atol=1e-9)
    assert np.allclose(end.velocity_ned_m_s, 0.0, atol=1e-9)
    assert np.allclose(end.euler_rad, start.euler_rad, atol=1e-12)
    assert np.allclose(end.body_rate_frd_rad_s, 0.0, atol=1e-12)
    assert np.allclose(end.specific_force_frd_m_s2, (0.0, 0.0, -G_M_S2), atol=1e-9)
    assert not end.landed


def test_free_fall_accelerates_at_g(airframe):
    """GIVEN airborne with the rotors stopped WHEN falling 3 s THEN v = g t,
    d = d0 + g t^2 / 2 (RK4 is exact for this) and the accelerometer reads zero."""
    sim = Simulator(airframe, initial_position_ned_m=(0.0, 0.0, -100.0))
    assert not sim.landed
    for k in range(1, 4):
        sim.advance((0.0,) * 4, 1.0)
        m = sim.truth()
        assert m.velocity_ned_m_s == pytest.approx((0.0, 0.0, G_M_S2 * k), abs=1e-9)
        assert m.position_ned_m == pytest.approx((0.0, 0.0, -100.0 + 0.5 * G_M_S2 * k**2),
                                                 abs=1e-9)
        assert m.specific_force_frd_m_s2 == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
