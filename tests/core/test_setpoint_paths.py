"""The setpoint paths of the manual modes and attitude offboard, against the in-test rigid body.

Each path closes a subset of the paper's loops (``ControlOutput.closed_loops``); the
monitor samples only those. As in test_closed_loop.py the plant has no rotor lag, so
the lead compensator is bypassed.
"""

import math

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import (ALL_LOOPS, AltitudeSetpoint, AttitudeSetpoint, ControllerConfig,
                            FlightController, Loop, PositionRateSetpoint, PositionSetpoint,
                            RateSetpoint, StabilityMonitor, Status, VelocitySetpoint)

from .rigid_body import RigidBodyPlant

START = (0.0, 0.0, -5.0)


class Flight:
    """The controller and the monitor on the rigid body, one Ts per step."""

    def __init__(self, name: str = "starmac"):
        self.config = ControllerConfig.from_airframe(load_airframe(name), lead_enabled=False)
        self.plant = RigidBodyPlant(self.config, zeta0=START, dt=0.002)
        self.fc = FlightController(self.config, zeta0_ned_m=START)
        self.fc.reset(self.plant.state(), rotor_thrust_N=self.config.hover_thrust_N / 4)
        self.monitor = StabilityMonitor(self.config.Ts_s, {loop: 1e-12 for loop in Loop}, 5.0)
        self.outputs = []

    def fly(self, setpoint, seconds: float):
        for _ in range(int(round(seconds / self.config.Ts_s))):
            out = self.fc.step(self.plant.state(), setpoint)
            self.monitor.update(out.signals, out.closed_loops)
            self.plant.advance(out.thrust_cmd_N, self.config.Ts_s)
            self.outputs.append(out)
        return self.outputs[-1]

    @property
    def position(self):
        return self.plant.x[0:3]

    @property
    def velocity(self):
        return self.plant.x[3:6]

    @property
    def eta(self):
        return self.plant.x[6:9]

    def samples(self) -> dict:
        return {loop: e.samples for loop, e in self.monitor.loops.items()}


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_position_rate_moves_the_setpoint_and_centred_holds_where_it_stopped(name):
    f = Flight(name)
    out = f.fly(PositionRateSetpoint((1.0, 0.0, 0.0), 0.0), 3.0)
    assert out.closed_loops == ALL_LOOPS
    # the rate limiter's point moved 3 m north at 1 m/s; the filter follows it
    assert f.fc.conditioner.rate_limiter.value == pytest.approx((3.0, 0.0, START[2]), abs=1e-9)
    f.fly(PositionRateSetpoint((0.0, 0.0, 0.0), 0.0), 30.0)
    np.testing.assert_allclose(f.position, (3.0, 0.0, START[2]), atol=0.01)
    assert np.linalg.norm(f.velocity) < 0.01


def test_position_rate_is_capped_by_the_rate_limiter():
    f = Flight()
    f.fly(PositionRateSetpoint((0.0, 30.0, -30.0), 0.0), 1.0)
    moved = np.subtract(f.fc.conditioner.rate_limiter.value, START)
    assert np.linalg.norm(moved) == pytest.approx(f.config.v_max_m_s * 1.0, rel=1e-9)
    assert moved[1] == pytest.approx(-moved[2])              # the direction is kept


def test_position_rate_with_a_lower_speed_limit():
    f = Flight()
    f.fc.step(f.plant.state(), PositionRateSetpoint((2.0, 0.0, 0.0), 0.0), speed_limit_m_s=0.5)
    assert f.fc.conditioner.rate_limiter.value[0] == pytest.approx(0.5 * f.config.Ts_s)


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_altitude_setpoint_climbs_at_the_demand_and_holds_the_commanded_tilt(name):
    f = Flight(name)
    out = f.fly(AltitudeSetpoint(-0.5, (0.1, -0.05, 0.3)), 15.0)
    assert out.closed_loops == frozenset({Loop.ANGULAR_MOMENTUM, Loop.ATTITUDE, Loop.VELOCITY})
    assert f.velocity[2] == pytest.approx(-0.5, abs=0.01)             # tilt-compensated climb
    np.testing.assert_allclose(f.eta, (0.1, -0.05, 0.3), atol=0.005)
    # tilted right and nose up: it accelerates east and south, no position loop holds it
    assert f.velocity[1] > 0.5 and f.velocity[0] > 0.2
    assert out.signals.x_zeta == (0.0, 0.0, 0.0)
    assert out.signals.x_vI[:2] == (0.0, 0.0) and out.signals.x_vI[2] != 0.0
    np.testing.assert_allclose(out.zeta_d_ned_m, f.outputs[-1].signals.y_zeta)   # follows the vehicle


def test_altitude_demand_and_tilt_are_limited():
    f = Flight()
    out = f.fly(AltitudeSetpoint(-50.0, (2.0, -2.0, 0.0)), 0.1)
    assert out.v_d_ned_m_s[2] == -f.config.v_max_m_s
    assert out.tilt_limited
    np.testing.assert_allclose(out.eta_set_rad[:2], (f.config.tilt_max_rad, -f.config.tilt_max_rad))


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_attitude_setpoint_holds_the_commanded_tilt_with_the_given_thrust(name):
    f = Flight(name)
    phi, theta = 0.15, -0.1
    T_c = f.config.hover_thrust_N / (math.cos(phi) * math.cos(theta))
    out = f.fly(AttitudeSetpoint((phi, theta, -0.4), T_c), 5.0)
    assert out.closed_loops == frozenset({Loop.ANGULAR_MOMENTUM, Loop.ATTITUDE})
    np.testing.assert_allclose(f.eta, (phi, theta, -0.4), atol=1e-3)
    assert out.T_c_N == T_c
    assert abs(f.velocity[2]) < 0.02                      # that thrust holds the height
    assert out.signals.x_vI == out.signals.x_zeta == (0.0, 0.0, 0.0)


def test_attitude_setpoint_thrust_is_at_least_zero():
    f = Flight()
    out = f.fly(AttitudeSetpoint((0.0, 0.0, 0.0), -5.0), 0.02)
    assert out.T_c_N == 0.0


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_rate_setpoint_closes_only_the_angular_momentum_loop(name):
    f = Flight(name)
    out = f.fly(RateSetpoint((0.0, 0.0, 0.5), f.config.hover_thrust_N), 3.0)
    assert out.closed_loops == frozenset({Loop.ANGULAR_MOMENTUM})
    np.testing.assert_allclose(f.plant.x[9:12], (0.0, 0.0, 0.5), atol=1e-6)   # w -> w_s
    y_w_set = np.array(f.config.I_b_kg_m2) * (0.0, 0.0, 0.5)
    np.testing.assert_allclose(out.Gamma_c_frd_Nm, f.config.k_yw * (y_w_set - out.signals.y_yw))
    assert out.signals.x_eta == (0.0, 0.0, 0.0)
    assert out.psi_d_rad == pytest.approx(f.eta[2], abs=0.02)    # the yaw filter follows the vehicle


def test_the_monitor_samples_only_the_closed_loops():
    f = Flight()
    f.fly(AttitudeSetpoint((0.05, 0.0, 0.0), f.config.hover_thrust_N), 1.0)
    steps = len(f.outputs)
    assert f.samples() == {Loop.ANGULAR_MOMENTUM: steps, Loop.ATTITUDE: steps, Loop.VELOCITY: 0,
                           Loop.POSITION: 0}
    f.fly(VelocitySetpoint((0.5, 0.0, 0.0), 0.0), 1.0)
    assert f.samples()[Loop.VELOCITY] == steps and f.samples()[Loop.POSITION] == 0
    f.fly(PositionSetpoint(f.position.copy(), 0.0), 1.0)
    assert f.samples()[Loop.POSITION] == steps
    reports = {r.loop: r for r in f.monitor.reports(f.fc.gains)}
    assert reports[Loop.ATTITUDE].status is Status.SATISFIED


def test_back_to_a_position_setpoint_is_bumpless():
    f = Flight()
    f.fly(AttitudeSetpoint((0.1, 0.0, 0.0), f.config.hover_thrust_N / math.cos(0.1)), 2.0)
    last_seen = f.outputs[-1].signals.y_zeta
    out = f.fc.step(f.plant.state(), PositionRateSetpoint((0.0, 0.0, 0.0), 0.0))
    np.testing.assert_allclose(out.zeta_d_ned_m, last_seen, atol=1e-12)   # where the vehicle was
