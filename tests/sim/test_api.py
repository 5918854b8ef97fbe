"""The public API: argument checks, outputs, reset."""

from __future__ import annotations

import dataclasses

import pytest

from airframes import G_M_S2
from sim import Imu, Measurement, Simulator


def test_defaults_start_landed_at_the_origin():
    sim = Simulator("starmac")
    m = sim.measure()
    assert isinstance(m, Measurement) and m == sim.truth()
    assert m.landed and m.time_s == 0.0 and m.position_ned_m == (0.0, 0.0, 0.0)
    assert sim.effects == frozenset() and sim.physics_rate_hz == 1000.0
    assert m.specific_force_frd_m_s2 == pytest.approx((0.0, 0.0, -G_M_S2))
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.time_s = 1.0


def test_imu_is_the_measured_accelerometer_and_gyro():
    sim = Simulator("hummingbird", effects="noise", start_hovering=True,
                    initial_position_ned_m=(0, 0, -1))
    sim.advance((1.2,) * 4, 0.01)
    imu, m = sim.imu(), sim.measure()
    assert isinstance(imu, Imu)
    assert (imu.time_s, imu.specific_force_frd_m_s2, imu.body_rate_frd_rad_s) == \
        (m.time_s, m.specific_force_frd_m_s2, m.body_rate_frd_rad_s)


@pytest.mark.parametrize("duration", [0.0, -0.01, 0.0105, 1e-4])
def test_duration_must_be_a_whole_number_of_physics_steps(duration):
    sim = Simulator("starmac")
    with pytest.raises(ValueError, match="whole number of physics steps"):
        sim.advance((0.0,) * 4, duration)
    assert sim.time_s == 0.0


@pytest.mark.parametrize("cmd", [(1.0, 1.0, 1.0), (1.0,) * 5, (1.0, float("nan"), 1.0, 1.0),
                                 (1.0, float("inf"), 1.0, 1.0)])
def test_thrust_commands_must_be_four_finite_values(cmd):
    with pytest.raises(ValueError, match="4 finite"):
        Simulator("starmac").advance(cmd, 0.02)


def test_unknown_effect_is_refused_by_the_constructor():
    with pytest.raises(ValueError, match="unknown effect 'gust'"):
        Simulator("starmac", effects="drag,gust")


def test_reset_takes_new_initial_conditions():
    sim = Simulator("starmac", start_hovering=True, initial_position_ned_m=(0, 0, -2))
    sim.advance((0.0,) * 4, 0.5)
    sim.reset(initial_position_ned_m=(1.0, 2.0, 0.0), start_hovering=False, initial_yaw_rad=0.5)
    m = sim.truth()
    assert m.time_s == 0.0 and m.landed and m.position_ned_m == (1.0, 2.0, 0.0)
    assert m.euler_rad == pytest.approx((0.0, 0.0, 0.5))
    assert sim.thrust_command_N == (0.0,) * 4
