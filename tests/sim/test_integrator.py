"""The fixed-step RK4: conservation for a torque-free body, and fourth-order convergence."""

from __future__ import annotations

import math

import numpy as np

from sim import Simulator, State, Wind
from sim.attitude import body_to_ned, quaternion_from_euler

from .helpers import hover_thrust_N


def _energy_and_momentum(airframe, state: State):
    I = np.array(airframe.physical.I_b_kg_m2)
    w = np.array(state.body_rate_frd_rad_s)
    L_ned = body_to_ned(*state.quaternion_wxyz, *(I * w))
    return 0.5 * float(w @ (I * w)), np.array(L_ned)


def test_torque_free_body_conserves_energy_and_inertial_angular_momentum(airframe):
    """GIVEN a tumbling vehicle with the motors off, in free fall
    WHEN integrating 20 s at 1 kHz
    THEN rotational energy and the NED angular momentum stay within 1e-9 (relative)."""
    sim = Simulator(airframe, initial_position_ned_m=(0.0, 0.0, -5000.0))
    sim.state = State(position_ned_m=(0.0, 0.0, -5000.0),
                      quaternion_wxyz=quaternion_from_euler(0.3, -0.4, 1.0),
                      body_rate_frd_rad_s=(2.0, -3.0, 1.5))
    E0, L0 = _energy_and_momentum(airframe, sim.state)
    worst_E = worst_L = 0.0
    for _ in range(20):
        sim.advance((0.0,) * 4, 1.0)
        E, L = _energy_and_momentum(airframe, sim.state)
        worst_E = max(worst_E, abs(E - E0) / E0)
        worst_L = max(worst_L, float(np.linalg.norm(L - L0) / np.linalg.norm(L0)))
    assert not sim.landed
    assert worst_E < 1e-9
    assert worst_L < 1e-9
    assert abs(np.linalg.norm(sim.state.quaternion_wxyz) - 1.0) < 1e-14


def _manoeuvre_final_state(airframe, rate_hz: float) -> np.ndarray:
    """A 1 s open-loop manoeuvre with flapping, drag and a steady wind."""
    T = hover_thrust_N(airframe)
    sim = Simulator(airframe, effects="flapping,drag,wind", physics_rate_hz=rate_hz,
                    wind=Wind(mean_ned_m_s=(1.0, -2.0, 0.0), gust_std_ned_m_s=(0.0, 0.0, 0.0)))
    sim.state = State(position_ned_m=(0.0, 0.0, -50.0), velocity_ned_m_s=(3.0, 1.0, -0.5),
                      quaternion_wxyz=quaternion_from_euler(0.1, -0.2, 0.5),
                      body_rate_frd_rad_s=(0.5, -0.3, 0.2), thrust_N=(T,) * 4)
    for k in range(50):
        a = 0.2 * math.sin(0.3 * k)
        sim.advance((T * (1 + a), T * (1 - a), T * (1 + 0.5 * a), T * (1 - 0.1 * a)), 0.02)
    x = sim.state.pack()
    return x


def test_rk4_converges_with_fourth_order(starmac):
    """GIVEN the same manoeuvre at 100, 200 and 400 Hz WHEN compared with 6400 Hz
    THEN each halving of dt cuts the error about 16x (2^4)."""
    reference = _manoeuvre_final_state(starmac, 6400.0)
    errors = [np.linalg.norm(_manoeuvre_final_state(starmac, r) - reference)
              for r in (100.0, 200.0, 400.0)]
    ratios = [errors[0] / errors[1], errors[1] / errors[2]]
    assert errors[2] > 1e-13, "errors at round-off level cannot show the order"
    assert all(12.0 < r < 20.0 for r in ratios), (errors, ratios)


def test_quaternion_stays_unit_even_at_a_coarse_step(starmac):
    """GIVEN a fast tumble (|w| = 20 rad/s) at 50 Hz, where RK4 alone drifts off the
    unit sphere WHEN integrating 10 s THEN the renormalised quaternion has norm 1."""
    sim = Simulator(starmac, physics_rate_hz=50.0, initial_position_ned_m=(0.0, 0.0, -1e4))
    sim.state = State(position_ned_m=(0.0, 0.0, -1e4), body_rate_frd_rad_s=(12.0, -14.0, 6.0))
    for _ in range(10):
        sim.advance((0.0,) * 4, 1.0)
        assert abs(np.linalg.norm(sim.state.quaternion_wxyz) - 1.0) < 1e-14
