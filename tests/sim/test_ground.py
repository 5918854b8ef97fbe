"""Ground contact: resting, lift-off and landing."""

from __future__ import annotations

import pytest

from sim import Simulator, State
from sim.attitude import quaternion_from_euler

from .helpers import hover_thrust_N


@pytest.mark.parametrize("effects", ["none", "all"])
def test_motors_off_on_the_ground_the_vehicle_stays_still_for_60_s(airframe, effects):
    """GIVEN the default start (landed at down = 0), yaw 1 rad, every effect incl. wind
    WHEN the motors stay off for 60 s THEN it neither sinks, slides nor tips."""
    sim = Simulator(airframe, effects=effects, seed=5, initial_yaw_rad=1.0)
    start = sim.state
    assert start.landed and start.position_ned_m == (0.0, 0.0, 0.0)
    for _ in range(60):
        sim.advance((0.0,) * 4, 1.0)
        state = sim.state
        assert state.landed and sim.truth().landed
        assert state.position_ned_m == start.position_ned_m
        assert state.quaternion_wxyz == start.quaternion_wxyz
        assert state.velocity_ned_m_s == (0.0, 0.0, 0.0)
        assert state.body_rate_frd_rad_s == (0.0, 0.0, 0.0)


def test_lift_off_when_thrust_exceeds_weight(airframe):
    """GIVEN landed WHEN commanding 1.3 x hover thrust THEN it stays landed while the
    lagging thrust is below the weight, lifts off in the first physics step that
    starts with thrust above the weight, and climbs."""
    T = hover_thrust_N(airframe)
    sim = Simulator(airframe, effects="flapping,drag")
    weight_N = 4 * T
    before = sim.state
    lifted_at = None
    for k in range(3000):
        sim.advance((1.3 * T,) * 4, 0.001)
        s = sim.state
        if s.landed:
            assert sum(before.thrust_N) <= weight_N * (1 + 1e-12)
            assert s.position_ned_m == (0.0, 0.0, 0.0)
        elif lifted_at is None:
            lifted_at = k
            assert sum(before.thrust_N) > weight_N
        assert s.position_ned_m[2] <= 0.0
        before = s
    assert lifted_at is not None and lifted_at > 0
    assert not sim.landed and sim.state.position_ned_m[2] < -0.5
    assert sim.state.velocity_ned_m_s[2] < 0.0


def test_a_landing_neither_goes_below_ground_nor_bounces(airframe):
    """GIVEN hovering 1 m up, slightly tilted, WHEN the thrust drops to 0.9 x hover
    THEN it descends, never below down = 0, touches down level with its yaw and
    stays on the ground (no bounce) although the motors still run."""
    T = hover_thrust_N(airframe)
    sim = Simulator(airframe, effects="flapping,drag")
    sim.state = State(position_ned_m=(0.0, 0.0, -1.0), thrust_N=(T,) * 4,
                      quaternion_wxyz=quaternion_from_euler(0.05, -0.03, 0.4))
    descent_speed = 0.0
    touchdown = None
    for k in range(4000):
        sim.advance((0.9 * T,) * 4, 0.001)
        s = sim.state
        assert s.position_ned_m[2] <= 0.0
        if touchdown is None:
            descent_speed = max(descent_speed, s.velocity_ned_m_s[2])
            if s.landed:
                touchdown = k
        else:
            assert s.landed, f"bounced at step {k}"
            assert s.velocity_ned_m_s == (0.0, 0.0, 0.0)
    assert touchdown is not None and touchdown < 3000
    assert descent_speed > 0.5
    roll, pitch, yaw = sim.truth().euler_rad
    assert (roll, pitch) == (0.0, 0.0) and yaw == pytest.approx(0.4, abs=0.05)
    assert sim.truth().specific_force_frd_m_s2 == pytest.approx((0.0, 0.0, -9.81), abs=1e-12)


def test_start_below_ground_is_refused(starmac):
    with pytest.raises(ValueError, match="below the ground"):
        Simulator(starmac, initial_position_ned_m=(0.0, 0.0, 0.5))


def test_landed_state_must_be_on_the_ground(starmac):
    sim = Simulator(starmac)
    with pytest.raises(ValueError, match="on it"):
        sim.state = State(position_ned_m=(0.0, 0.0, -1.0), landed=True)


def test_the_accelerometer_feels_the_touchdown(airframe):
    """GIVEN descending onto the ground at the control rate WHEN it touches down THEN the
    velocity its specific-force samples integrate to (``R f + g e_D`` times the period, as an
    IMU's delta velocity) is the true one, 0: the sample after the touchdown carries the
    gear's impulse. Without it the accelerometer said the vehicle never stopped, and an
    estimator flying on it kept descending into the ground (the estwire touchdown bug)."""
    from sim.attitude import body_to_ned
    from sim.params import G_M_S2

    T = hover_thrust_N(airframe)
    period = airframe.control.Ts_s
    sim = Simulator(airframe, effects="none")
    sim.state = State(position_ned_m=(0.0, 0.0, -1.0), thrust_N=(T,) * 4,
                      quaternion_wxyz=quaternion_from_euler(0.0, 0.0, 0.4))
    v_imu = [0.0, 0.0, 0.0]
    touchdown_speed = None
    for _ in range(round(5.0 / period)):
        before = sim.state.velocity_ned_m_s[2]
        sim.advance((0.9 * T,) * 4, period)
        m = sim.truth()
        a = body_to_ned(*m.quaternion_wxyz, *m.specific_force_frd_m_s2)
        for i in range(3):
            v_imu[i] += (a[i] + (G_M_S2 if i == 2 else 0.0)) * period
        if m.landed and touchdown_speed is None:
            touchdown_speed = before
    assert touchdown_speed is not None and touchdown_speed > 0.5
    assert sim.landed and sim.state.velocity_ned_m_s == (0.0, 0.0, 0.0)
    assert v_imu == pytest.approx([0.0, 0.0, 0.0], abs=0.02)
    assert sim.truth().specific_force_frd_m_s2 == pytest.approx((0.0, 0.0, -G_M_S2), abs=1e-12)
