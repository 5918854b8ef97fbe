"""Rotor lag, eq. (17), and the thrust saturation sigma."""

from __future__ import annotations

import math

import pytest

from sim import Simulator


@pytest.mark.parametrize("T_c", [0.5, 2.0])
def test_step_response_of_one_rotor_is_first_order(airframe, T_c):
    """GIVEN the rotors stopped (landed) WHEN rotor 1 gets a step command T_c
    THEN T_1(t) = T_c (1 - exp(-t / tau)) and the other rotors stay at 0.
    (RK4 at dt / tau = 0.02 is within 1e-9 of the exponential, hence rel=1e-8.)"""
    tau = airframe.physical.tau_s
    sim = Simulator(airframe)
    for k in range(1, 31):
        sim.advance((T_c, 0.0, 0.0, 0.0), 0.01)
        T = sim.state.thrust_N
        assert T[0] == pytest.approx(T_c * (1.0 - math.exp(-0.01 * k / tau)), rel=1e-8)
        assert T[1:] == (0.0, 0.0, 0.0)
    assert sim.landed  # one rotor cannot lift the vehicle


@pytest.mark.parametrize("command, expected", [(1e3, "Tmax"), (-5.0, 0.0)])
def test_commands_saturate_to_0_Tmax(airframe, command, expected):
    """GIVEN rotors at half thrust WHEN commanding beyond the limits for 20 tau
    THEN the thrust settles at the limit and never leaves [0, Tmax]."""
    Tmax = airframe.physical.Tmax_N
    target = Tmax if expected == "Tmax" else expected
    sim = Simulator(airframe, initial_position_ned_m=(0.0, 0.0, -1e4))
    sim.state = sim.state.__class__(position_ned_m=(0.0, 0.0, -1e4), thrust_N=(Tmax / 2,) * 4)
    for _ in range(40):
        sim.advance((command,) * 4, airframe.physical.tau_s / 2)
        assert all(0.0 <= T <= Tmax for T in sim.state.thrust_N)
    assert sim.state.thrust_N == pytest.approx((target,) * 4, abs=Tmax * 1e-8)
