"""SET_ATTITUDE_TARGET's type_mask (PX4's reading) and MANUAL_CONTROL's target, through the
real handlers into the vehicle, messages encoded by pymavlink's codec (the dialect)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import AttitudeSetpoint, RateSetpoint, VehicleState
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.handlers import GcsHandlers
from autopilot.mavlink.telemetry import Scheduler, VehicleTelemetry
from autopilot.mavlink.translate import euler_to_quaternion
from autopilot.navigator import FlightMode
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle

HOVERING = VehicleState(np.array([0.0, 0.0, -5.0]), np.zeros(3), np.array([0.0, 0.0, 0.4]), np.zeros(3))


@pytest.fixture
def wired():
    vehicle = Vehicle(ParamStore(load_airframe("starmac")))
    handlers = GcsHandlers(vehicle, 1, 1, VehicleTelemetry(vehicle, mav.MAV_AUTOPILOT_PX4, lambda cls: None),
                           Scheduler())
    vehicle.on_sensors(0, HOVERING)
    return vehicle, handlers


def deliver(handlers, msg):
    """The message as it arrives: packed by a ground station, decoded by pymavlink."""
    wire = msg.pack(mav.MAVLink(None, srcSystem=255, srcComponent=190))
    return handlers.handle(mav.MAVLink(None).decode(bytearray(wire)))


def attitude_target(mask, q=(1.0, 0.0, 0.0, 0.0), rates=(0.0, 0.0, 0.0), thrust=0.5, target=1):
    return mav.MAVLink_set_attitude_target_message(0, target, 1, mask, q, *rates, thrust)


def flown(vehicle):
    """The controller setpoint the offboard input gives now."""
    return vehicle.navigator.offboard.control(0.02, 0.0, 4.0 * vehicle.config.Tmax_N)


def test_attitude_with_rates_ignored_is_an_attitude_setpoint(wired):
    vehicle, handlers = wired
    q = euler_to_quaternion(0.2, -0.1, 1.0)
    deliver(handlers, attitude_target(0b111, q=q, thrust=0.6))      # MAVSDK set_attitude's mask
    sp = flown(vehicle)
    assert isinstance(sp, AttitudeSetpoint)
    np.testing.assert_allclose(sp.eta_s_rad, (0.2, -0.1, 1.0), atol=1e-6)
    assert sp.T_c_N == pytest.approx(0.6 * 4 * vehicle.config.Tmax_N, rel=1e-6)   # float32 on the wire
    assert vehicle.set_mode(FlightMode.OFFBOARD) is None


def test_a_non_unit_quaternion_is_normalised(wired):
    vehicle, handlers = wired
    deliver(handlers, attitude_target(0, q=tuple(2.0 * v for v in euler_to_quaternion(0.1, 0.0, 0.0))))
    np.testing.assert_allclose(flown(vehicle).eta_s_rad, (0.1, 0.0, 0.0), atol=1e-6)


def test_attitude_ignored_flies_the_body_rates(wired):
    vehicle, handlers = wired
    deliver(handlers, attitude_target(128, rates=(0.1, -0.2, 0.3), thrust=0.4))   # set_attitude_rate's
    sp = flown(vehicle)
    assert isinstance(sp, RateSetpoint)
    np.testing.assert_allclose(sp.w_s_frd_rad_s, (0.1, -0.2, 0.3), rtol=1e-6)
    deliver(handlers, attitude_target(128 | 4, rates=(0.1, -0.2, 0.3)))          # yaw rate ignored
    np.testing.assert_allclose(flown(vehicle).w_s_frd_rad_s, (0.1, -0.2, 0.0), rtol=1e-6)


def test_thrust_ignored_is_zero(wired):
    vehicle, handlers = wired
    deliver(handlers, attitude_target(64, thrust=0.7))
    assert flown(vehicle).T_c_N == 0.0                         # PX4: no throttle, no thrust


def test_neither_attitude_nor_roll_and_pitch_rates_is_refused(wired):
    vehicle, handlers = wired
    deliver(handlers, attitude_target(128 | 1))
    assert vehicle.navigator.offboard.setpoint is None
    assert any("ignores attitude and body rates" in e.text for e in vehicle.take_events())


def test_another_system_s_attitude_target_is_not_ours(wired):
    vehicle, handlers = wired
    deliver(handlers, attitude_target(0, target=2))
    assert vehicle.navigator.offboard.setpoint is None


@pytest.mark.parametrize("target, taken", [(1, True), (0, True), (2, False)])
def test_manual_control_to_us_or_to_all_is_taken(wired, target, taken):
    vehicle, handlers = wired
    deliver(handlers, mav.MAVLink_manual_control_message(target, 1000, -500, 250, 0, 0))
    assert (vehicle.manual_control_s is not None) == taken
    if taken:
        s = vehicle.navigator.manual.sticks
        assert (s.pitch, s.roll, s.throttle, s.yaw) == (1.0, -0.5, -0.5, 0.0)
        assert vehicle.manual_control_age(0.0) == 0.0
        assert not math.isnan(s.throttle)
