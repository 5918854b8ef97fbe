"""Offboard: frames, the setpoint stream, yaw rate, stale setpoints (the commander acts), from the ground."""

import math

import numpy as np
import pytest

from autopilot.core import PositionSetpoint, VehicleState, VelocitySetpoint
from autopilot.navigator import FlightMode, ModeChanged, OffboardSetpoint
from autopilot.navigator import offboard as ob

from .kinematic import KinematicFlight


def state_at(position, yaw_rad):
    return VehicleState(np.array(position, float), np.zeros(3), np.array([0.0, 0.0, yaw_rad]), np.zeros(3))


@pytest.mark.parametrize("frame, position, velocity", [
    (ob.FRAME_LOCAL_NED, (1.0, 2.0, -3.0), (1.0, 0.0, 0.0)),
    (ob.FRAME_LOCAL_OFFSET_NED, (11.0, 22.0, -8.0), (1.0, 0.0, 0.0)),
    (ob.FRAME_BODY_OFFSET_NED, (11.0, 22.0, -8.0), (1.0, 0.0, 0.0)),
    (ob.FRAME_BODY_NED, (10.0 - 2.0, 20.0 + 1.0, -8.0), (0.0, 1.0, 0.0)),
    (ob.FRAME_BODY_FRD, (10.0 - 2.0, 20.0 + 1.0, -8.0), (0.0, 1.0, 0.0)),
])
def test_frames_resolve_to_local_ned(frame, position, velocity):
    here = state_at((10.0, 20.0, -5.0), math.pi / 2)          # facing east
    sp = ob.resolve(OffboardSetpoint((1.0, 2.0, -3.0), (1.0, 0.0, 0.0), 0.3, None, frame), here)
    np.testing.assert_allclose(sp.position_ned_m, position, atol=1e-12)
    np.testing.assert_allclose(sp.velocity_ned_m_s, velocity, atol=1e-12)
    assert sp.frame == ob.FRAME_LOCAL_NED and sp.yaw_rad == 0.3


def test_unusable_setpoints_are_refused():
    f = KinematicFlight()
    assert f.nav.offboard_setpoint(0.0, OffboardSetpoint()) is not None          # nothing to fly
    assert f.nav.offboard_setpoint(0.0, OffboardSetpoint((0, 0, 0), frame=3)) is not None
    assert f.nav.offboard_setpoint(0.0, OffboardSetpoint((math.nan, 0, 0))) is not None


def stream(f, seconds, sp):
    """Send ``sp`` at 20 Hz (MAVSDK's rate) while flying."""
    for _ in range(int(round(seconds / f.dt_s))):
        if round(f.t_s / f.dt_s) % 2 == 0 or f.dt_s >= 0.05:
            assert f.nav.offboard_setpoint(f.t_s, sp) is None
        f.step()


def test_offboard_needs_a_fresh_setpoint():
    f = KinematicFlight()
    f.arm()
    assert f.nav.set_mode(FlightMode.OFFBOARD) is not None
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint((0.0, 0.0, 0.0)))
    f.run(2.0)
    assert f.nav.set_mode(FlightMode.OFFBOARD) is not None                       # too old
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint((0.0, 0.0, 0.0)))
    assert f.nav.set_mode(FlightMode.OFFBOARD) is None


def test_offboard_position_from_the_ground_and_stop_to_hold():
    f = KinematicFlight()
    f.arm()
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint((0.0, 0.0, 0.0), yaw_rad=0.0))
    assert f.nav.start_offboard() is None
    stream(f, 1.0, OffboardSetpoint((0.0, 0.0, 0.0), yaw_rad=0.0))
    assert f.armed and f.nav.mode is FlightMode.OFFBOARD
    stream(f, 8.0, OffboardSetpoint((5.0, -3.0, -5.0), yaw_rad=1.0))
    np.testing.assert_allclose(f.position, [5.0, -3.0, -5.0], atol=0.01)
    assert f.vehicle.psi == pytest.approx(1.0, abs=0.01)
    assert f.out.speed_limit_m_s is None
    assert f.nav.hold() is None                                                  # offboard.stop()
    f.run(3.0)
    np.testing.assert_allclose(f.position, [5.0, -3.0, -5.0], atol=0.05)


def test_offboard_velocity_body_with_yaw_rate():
    f = KinematicFlight()
    f.arm()
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint(velocity_ned_m_s=(0, 0, 0), yaw_rate_rad_s=0.0,
                                                    frame=ob.FRAME_BODY_NED))
    assert f.nav.start_offboard() is None
    stream(f, 3.0, OffboardSetpoint(velocity_ned_m_s=(0.0, 0.0, -1.0), yaw_rate_rad_s=0.5,
                                    frame=ob.FRAME_BODY_NED))
    assert isinstance(f.out.setpoint, VelocitySetpoint)
    assert f.position[2] == pytest.approx(-3.0, abs=0.1)                        # climbed 1 m/s
    assert f.out.setpoint.psi_s_rad == pytest.approx(1.5, abs=0.03)              # 0.5 rad/s for 3 s
    stream(f, 2.0, OffboardSetpoint(velocity_ned_m_s=(1.0, 0.0, 0.0), yaw_rate_rad_s=0.0,
                                    frame=ob.FRAME_BODY_FRD))
    heading = math.atan2(f.vehicle.v[1], f.vehicle.v[0])
    assert heading == pytest.approx(f.vehicle.psi, abs=0.05)                     # forward = nose


def test_offboard_velocity_ned():
    f = KinematicFlight()
    f.arm()
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint(velocity_ned_m_s=(0, 0, 0), yaw_rad=0.0))
    f.nav.start_offboard()
    stream(f, 2.0, OffboardSetpoint(velocity_ned_m_s=(0.0, 0.0, -2.0), yaw_rad=0.0))
    stream(f, 2.0, OffboardSetpoint(velocity_ned_m_s=(1.0, 2.0, 0.0), yaw_rad=0.0))
    np.testing.assert_allclose(f.vehicle.v, [1.0, 2.0, 0.0], atol=1e-9)


def test_setpoints_stopping_go_stale_after_com_of_loss_t_and_the_last_one_is_flown():
    """The mode change on offboard loss is the commander's (tests/commander); the navigator
    says when the setpoints went stale and holds the last position setpoint meanwhile."""
    f = KinematicFlight()
    f.arm()
    f.nav.offboard_setpoint(f.t_s, OffboardSetpoint((0.0, 0.0, -3.0)))
    f.nav.start_offboard()
    stream(f, 5.0, OffboardSetpoint((0.0, 0.0, -3.0)))
    f.take_events()
    lost_s = f.t_s
    assert f.run(3.0, until=lambda f: not f.nav.offboard_fresh(f.t_s))
    assert f.t_s - lost_s == pytest.approx(1.0, abs=0.1)                        # COM_OF_LOSS_T
    assert f.of_type(ModeChanged) == [] and f.nav.mode is FlightMode.OFFBOARD
    f.run(3.0)
    assert isinstance(f.out.setpoint, PositionSetpoint)
    assert f.position[2] == pytest.approx(-3.0, abs=0.1)