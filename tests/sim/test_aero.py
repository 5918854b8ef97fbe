"""Blade flapping, rotor drag (H-force) and body drag (docs/aerodynamics.md)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from sim import State, derivative
from sim._jit import to_list, vector
from sim.aero import body_drag, rotor_wrench
from sim.params import make_params
from sim.wind import Wind

from .helpers import hover_thrust_N

DIRECTIONS_RAD = [0.0, math.pi / 2, 2.5, -2.0]


def _wrench(airframe, effects, v_air_frd, body_rate=(0.0, 0.0, 0.0)):
    T = hover_thrust_N(airframe)
    x = vector(State((0, 0, -5.0), thrust_N=(T,) * 4, body_rate_frd_rad_s=body_rate).pack())
    p = make_params(airframe, frozenset(effects), Wind(), 1e-3)
    f = rotor_wrench(x, *v_air_frd, p)
    return np.array(f[:3]), np.array(f[3:]), T


@pytest.mark.parametrize("direction", DIRECTIONS_RAD)
def test_flapping_force_and_moment_oppose_horizontal_motion(airframe, direction):
    """GIVEN flapping only and a horizontal airspeed of 3 m/s in some direction
    WHEN summing the four rotors THEN the in-plane force points against the motion
    with magnitude 4 T sin(a1s), and the moment 4 (T h sin a1s + k_beta a1s) is about
    e_z x v (it pitches the nose up when flying forwards)."""
    speed = 3.0
    v_hat = np.array([math.cos(direction), math.sin(direction), 0.0])
    force, moment, T = _wrench(airframe, {"flapping"}, speed * v_hat)
    aero = airframe.aero
    a1s = aero.k_f_rad_s_m * speed
    assert force[:2] == pytest.approx(-4 * T * math.sin(a1s) * v_hat[:2], rel=1e-12, abs=1e-12)
    assert force[2] == pytest.approx(-4 * T * math.cos(a1s), rel=1e-12)
    axis = np.cross([0.0, 0.0, 1.0], v_hat)
    expected = 4 * (T * aero.h_m * math.sin(a1s) + aero.k_beta_Nm_rad * a1s) * axis
    assert moment == pytest.approx(expected, rel=1e-12, abs=1e-12)
    if direction == 0.0:
        assert force[0] < 0.0 and moment[1] > 0.0   # forward flight: drag back, nose up


@pytest.mark.parametrize("effects", [{"flapping"}, {"drag"}, {"flapping", "drag"}])
def test_aero_forces_and_moments_vanish_at_zero_airspeed(airframe, effects):
    """GIVEN hover thrust, no rotation and no airspeed THEN only the thrust remains."""
    force, moment, T = _wrench(airframe, effects, (0.0, 0.0, 0.0))
    assert tuple(force) == (0.0, 0.0, -4 * T)
    assert tuple(moment) == (0.0, 0.0, 0.0)


def test_no_flapping_when_moving_with_the_wind(airframe):
    """GIVEN all aero effects and a vehicle moving exactly with the air THEN the
    derivative equals the one without aero effects (airspeed, not ground speed, counts)."""
    T = hover_thrust_N(airframe)
    x = vector(State((0, 0, -5.0), velocity_ned_m_s=(2.0, -1.0, 0.5), thrust_N=(T,) * 4).pack())
    u = [T] * 4 + [2.0, -1.0, 0.5]
    aero = make_params(airframe, frozenset({"flapping", "drag", "wind"}), Wind(), 1e-3)
    with_aero = derivative(0.0, x, vector(u), aero)
    without = derivative(0.0, x, vector(u), make_params(airframe, frozenset(), Wind(), 1e-3))
    assert np.allclose(to_list(with_aero), to_list(without), rtol=0, atol=1e-12)


def test_off_switch_removes_flapping(airframe):
    """GIVEN airspeed but flapping and drag off THEN the rotors give pure thrust."""
    force, moment, T = _wrench(airframe, set(), (3.0, 1.0, 0.0))
    assert tuple(force) == (0.0, 0.0, -4 * T) and tuple(moment) == (0.0, 0.0, 0.0)


def test_rotor_drag_is_linear_in_airspeed_and_acts_at_the_hub(airframe):
    """GIVEN drag only, forward airspeed u THEN F_x = -4 k_H T u, and the hub height h
    gives the nose-up moment 4 h k_H T u."""
    u = 2.0
    force, moment, T = _wrench(airframe, {"drag"}, (u, 0.0, 0.0))
    k_H, h = airframe.aero.k_H_s_m, airframe.aero.h_m
    assert force == pytest.approx((-4 * k_H * T * u, 0.0, -4 * T), rel=1e-12, abs=1e-15)
    assert moment == pytest.approx((0.0, 4 * h * k_H * T * u, 0.0), rel=1e-12, abs=1e-15)


def test_rotation_makes_the_rotors_flap_against_it(airframe):
    """GIVEN a roll rate in still air THEN the flapping moment opposes the rotation
    (the hubs move through the air at w x r_i)."""
    _, moment, _ = _wrench(airframe, {"flapping"}, (0.0, 0.0, 0.0), body_rate=(2.0, 0.0, 0.0))
    assert moment[0] < 0.0


def test_body_drag_is_quadratic_and_opposes_the_airspeed(airframe):
    p = make_params(airframe, frozenset({"drag"}), Wind(), 1e-3)
    v = np.array([3.0, -4.0, 0.0])
    c_D = airframe.aero.c_D_N_s2_m2
    assert body_drag(*v, p) == pytest.approx(tuple(-c_D * 5.0 * v), rel=1e-12)
    off = make_params(airframe, frozenset(), Wind(), 1e-3)
    assert body_drag(*v, off) == (-0.0, 0.0, -0.0)
