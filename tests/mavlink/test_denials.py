"""Every COMMAND_ACK DENIED comes with a STATUSTEXT saying why (docs/vehicle.md, Commands).

The walk: every command of the handlers' table, with parameters no command accepts
(NaN, infinities, out-of-range numbers), as COMMAND_LONG and COMMAND_INT; each DENIED
must have queued a reason naming the command. Then the local-frame takeoff.
"""

import itertools
import math

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import VehicleState
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.handlers import GcsHandlers
from autopilot.mavlink.telemetry import DEFAULT_RATES_HZ, Scheduler, VehicleTelemetry
from autopilot.navigator import FlightMode
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle

GCS = (255, 190)
BAD_VALUES = (math.nan, math.inf, -math.inf, -7.0, 5.0, 1e9)


def wire(msg):
    packer = mav.MAVLink(None, srcSystem=GCS[0], srcComponent=GCS[1])
    parser = mav.MAVLink(None)
    return parser.parse_char(msg.pack(packer))


def hovering_vehicle():
    vehicle = Vehicle(ParamStore(load_airframe("starmac")))
    state = VehicleState(np.array([0.0, 0.0, -5.0]), np.zeros(3), np.zeros(3), np.zeros(3))
    vehicle.on_sensors(1_000_000, state)
    vehicle.arm()
    telemetry = VehicleTelemetry(vehicle, mav.MAV_AUTOPILOT_PX4, lambda cls: None)
    scheduler, builders = Scheduler(), telemetry.builders()
    for name, rate_hz in DEFAULT_RATES_HZ.items():
        scheduler.add(name, rate_hz, builders[name])
    return vehicle, GcsHandlers(vehicle, 1, 1, telemetry, scheduler)


def send(handlers, msg):
    (ack, *_) = handlers.handle(wire(msg))
    return ack


def long(command, params):
    return mav.MAVLink_command_long_message(1, 1, command, 0, *params)


def int_(command, frame, params):
    p1, p2, p3, p4, x, y, z = params
    xi = 0 if not math.isfinite(x) else int(max(-2**31, min(2**31 - 1, x)))
    yi = 0 if not math.isfinite(y) else int(max(-2**31, min(2**31 - 1, y)))
    return mav.MAVLink_command_int_message(1, 1, frame, command, 0, 0, p1, p2, p3, p4, xi, yi, z)


def test_every_denied_command_says_why():
    vehicle, handlers = hovering_vehicle()
    denied = set()
    for command in handlers._commands:
        name = mav.enums["MAV_CMD"][command].name.removeprefix("MAV_CMD_")
        for value, slot in itertools.product(BAD_VALUES, range(7)):
            params = [0.0] * 7
            params[slot] = value
            for msg in (long(command, params), int_(command, mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, params)):
                vehicle.take_events()
                ack = send(handlers, msg)
                if ack.result != mav.MAV_RESULT_DENIED:
                    continue
                denied.add(command)
                texts = [e.text for e in vehicle.take_events()]
                assert texts, f"{name} {params} denied without a STATUSTEXT"
                assert all(len(t) <= 80 for t in texts), texts
    # the walk reached the denials of the commands that check their parameters
    assert {mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_REPOSITION,
            mav.MAV_CMD_DO_SET_MODE, mav.MAV_CMD_DO_CHANGE_SPEED, mav.MAV_CMD_CONDITION_YAW,
            mav.MAV_CMD_DO_SET_HOME, mav.MAV_CMD_SET_MESSAGE_INTERVAL, mav.MAV_CMD_REQUEST_MESSAGE,
            mav.MAV_CMD_DO_PAUSE_CONTINUE, mav.MAV_CMD_DO_SET_STANDARD_MODE,
            mav.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES} <= denied


@pytest.mark.parametrize("command, params, says", [
    (mav.MAV_CMD_COMPONENT_ARM_DISARM, (5,), "Arm/disarm denied: param1 5"),
    (mav.MAV_CMD_NAV_TAKEOFF, (0, 0, 0, 0, 0, 0, math.inf), "Takeoff denied"),
    (mav.MAV_CMD_DO_SET_MODE, (1, 99, 0), "Set mode denied: mode 99/0"),
    (mav.MAV_CMD_DO_CHANGE_SPEED, (1, -5, -1, 0), "Change speed denied: -5 m/s"),
    (mav.MAV_CMD_SET_MESSAGE_INTERVAL, (33, -7), "Message interval denied: -7 us"),
])
def test_the_reason_is_specific(command, params, says):
    vehicle, handlers = hovering_vehicle()
    vehicle.take_events()
    assert send(handlers, long(command, list(params) + [0.0] * (7 - len(params)))).result == mav.MAV_RESULT_DENIED
    assert any(says in e.text for e in vehicle.take_events())


def test_change_speed_minus_two_restores_the_cruise_speed():
    vehicle, handlers = hovering_vehicle()
    assert send(handlers, long(mav.MAV_CMD_DO_CHANGE_SPEED, [1, 8, -1, 0, 0, 0, 0])).result == 0
    assert vehicle.navigator.speed_limit_m_s == 8.0
    assert send(handlers, long(mav.MAV_CMD_DO_CHANGE_SPEED, [1, -2, -1, 0, 0, 0, 0])).result == 0
    assert vehicle.navigator.speed_limit_m_s == vehicle.navigator.config.cruise_speed_m_s


def test_takeoff_as_command_int_in_the_local_frame_climbs_to_minus_z():
    vehicle, handlers = hovering_vehicle()
    msg = int_(mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_LOCAL_NED, (0, 0, 0, math.nan, 0, 0, -7.5))
    assert send(handlers, msg).result == mav.MAV_RESULT_ACCEPTED
    assert vehicle.mode is FlightMode.TAKEOFF and vehicle.navigator._takeoff_alt_m == pytest.approx(7.5)
    vehicle.take_events()
    below = int_(mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_FRAME_LOCAL_NED, (0, 0, 0, math.nan, 0, 0, 2.0))
    assert send(handlers, below).result == mav.MAV_RESULT_DENIED        # z down: 2 m underground
    assert any("-2 m above home" in e.text for e in vehicle.take_events())
