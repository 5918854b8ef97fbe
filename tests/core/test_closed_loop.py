"""The flight controller against the in-test rigid-body plant (eqs. 8-12, no rotor lag).

With no rotor lag in the plant there is nothing for the lead compensator to
cancel, so it is bypassed (LEAD_EN = 0); the simulator tests fly it with lag.
"""

import math

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import (ControllerConfig, FlightController, PositionSetpoint, StabilityMonitor,
                            Status, VelocitySetpoint, Loop)

from .rigid_body import RigidBodyPlant


def fly(name, setpoint, seconds, start=(0.0, 0.0, -1.0), monitor=False):
    config = ControllerConfig.from_airframe(load_airframe(name), lead_enabled=False)
    plant = RigidBodyPlant(config, zeta0=start, dt=0.002)
    fc = FlightController(config, zeta0_ned_m=start)
    fc.reset(plant.state(), rotor_thrust_N=config.hover_thrust_N / 4)
    mon = StabilityMonitor(config.Ts_s, {loop: 1e-8 for loop in Loop}, 5.0)
    history = []
    for _ in range(int(round(seconds / config.Ts_s))):
        state = plant.state()
        out = fc.step(state, setpoint)
        mon.update(out.signals)
        plant.advance(out.thrust_cmd_N, config.Ts_s)
        history.append((state, out))
    return config, plant, history, mon.reports(fc.gains)


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
def test_holds_hover(name):
    _, plant, _, _ = fly(name, PositionSetpoint(np.array([0.0, 0.0, -1.0]), 0.0), 10.0)
    np.testing.assert_allclose(plant.x[0:3], [0.0, 0.0, -1.0], atol=1e-6)
    np.testing.assert_allclose(plant.x[3:12], 0.0, atol=1e-6)


@pytest.mark.parametrize("name", ["starmac", "hummingbird"])
@pytest.mark.parametrize("step", [(1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, -1.0)])
def test_settles_a_1m_step_inside_the_tilt_limit(name, step):
    target = np.array([0.0, 0.0, -1.0]) + step
    config, plant, history, reports = fly(name, PositionSetpoint(target, 0.0), 25.0)
    np.testing.assert_allclose(plant.x[0:3], target, atol=0.02)
    assert np.linalg.norm(plant.x[3:6]) < 0.02
    tilt = max(max(abs(s.eta_rad[0]), abs(s.eta_rad[1])) for s, _ in history)
    assert tilt <= config.tilt_max_rad
    assert (tilt > 0.01) == (step[2] == 0.0)      # horizontal steps tilt, vertical ones do not
    assert not any(any(out.saturated) for _, out in history)
    # the monitor saw the step in the inertial loops, and in the attitude loops if it tilted
    excited = {r.loop for r in reports if r.status is not Status.INSUFFICIENT_EXCITATION}
    assert {Loop.VELOCITY, Loop.POSITION} <= excited
    assert (Loop.ATTITUDE in excited) == (step[2] == 0.0)


def test_yaw_is_controlled_independently_of_position():
    _, plant, history, _ = fly("starmac", PositionSetpoint(np.array([0.0, 0.0, -1.0]), math.pi / 2), 15.0)
    assert plant.x[8] == pytest.approx(math.pi / 2, abs=0.01)
    drift = max(np.linalg.norm(s.zeta_ned_m - [0.0, 0.0, -1.0]) for s, _ in history)
    assert drift < 0.01


def test_velocity_setpoint_bypasses_the_position_loop():
    _, plant, history, _ = fly("hummingbird", VelocitySetpoint(np.array([1.0, -0.5, 0.0]), 0.0), 10.0)
    np.testing.assert_allclose(plant.x[3:6], [1.0, -0.5, 0.0], atol=0.01)
    # the conditioned position setpoint follows the vehicle, ready for a bumpless switch back
    _, out = history[-1]
    np.testing.assert_allclose(out.zeta_d_ned_m, history[-1][0].zeta_ned_m)


def test_velocity_demand_is_limited_to_v_max():
    config, plant, _, _ = fly("hummingbird", VelocitySetpoint(np.array([30.0, 0.0, 0.0]), 0.0), 15.0)
    assert np.linalg.norm(plant.x[3:6]) == pytest.approx(config.v_max_m_s, abs=0.02)


def test_gain_change_takes_effect_at_the_next_step():
    config = ControllerConfig.from_airframe(load_airframe("starmac"))
    plant = RigidBodyPlant(config)
    fc = FlightController(config, zeta0_ned_m=(0.0, 0.0, -1.0))
    setpoint = PositionSetpoint(np.array([0.0, 0.0, -1.0]), 0.0)
    state = plant.state()
    state = type(state)(state.zeta_ned_m, state.v_I_ned_m_s, state.eta_rad, np.array([0.5, 0.0, 0.0]))
    before = fc.step(state, setpoint).Gamma_c_frd_Nm[0]
    fc.configure(config.with_values(k_yw=2 * config.k_yw))
    after = fc.step(state, setpoint).Gamma_c_frd_Nm[0]
    assert after == pytest.approx(2 * before, rel=1e-6)
