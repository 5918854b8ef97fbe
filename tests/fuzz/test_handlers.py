"""Property-based fuzzing of every handler that parses fields: GcsHandlers (commands, modes,
offboard setpoints, FTP, PING), ParamProtocol and MissionProtocol, behind the real adapter
(an AutopilotNode without sockets to ground stations) with the vehicle on the ground, armed,
or taking off. Messages are valid-CRC frames of the handled types with random fields (NaN,
infinities, extremes), biased towards our system id, the supported commands and the real
parameter names, and parsed by pymavlink as the link parses them.

Each handler is called directly, not through ``GcsHandlers.handle``'s safety net, so an
exception it would swallow (a command left without its COMMAND_ACK) fails here; every reply
must pack; every control step after must give finite thrusts."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from airframes import load_airframe
from autopilot.core import VehicleState
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.handlers import GcsHandlers
from autopilot.mavlink.node import AutopilotNode, NodeConfig
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle

from .frames import addressed

BY_NAME = {cls.msgname: cls for cls in mav.mavlink_map.values()}
HANDLED = sorted(name[3:] for name in dir(GcsHandlers) if name.startswith("on_"))
AIRFRAME = load_airframe("starmac")
TS_US = round(AIRFRAME.control.Ts_s * 1e6)
HOVER = VehicleState(np.array([0.0, 0.0, -5.0]), np.zeros(3), np.zeros(3), np.zeros(3))
GROUND = VehicleState(np.zeros(3), np.zeros(3), np.zeros(3), np.zeros(3))
PARAM_NAMES = [d.name for d in ParamStore(AIRFRAME).definitions]


def _supported_commands() -> list[int]:
    node = _node("disarmed")
    try:
        return sorted(node.handlers._commands)
    finally:
        node.close()


def _node(situation: str) -> AutopilotNode:
    node = AutopilotNode(Vehicle(ParamStore(AIRFRAME)), NodeConfig(hil_address=("127.0.0.1", 9), links=[]))
    v = node.vehicle
    state = GROUND if situation == "disarmed" else HOVER
    for k in range(5):
        v.on_sensors(k * TS_US, state)
    if situation != "disarmed":
        assert v.arm(force=True) is None
    if situation == "taking off":
        assert v.takeoff(None) is None
    return node


@st.composite
def handled_messages(draw, commands):
    """A message of a handled type as the link delivers it (pymavlink-parsed), mostly for us."""
    msg = draw(addressed([BY_NAME[name] for name in HANDLED]))
    if hasattr(msg, "target_system") and not draw(st.integers(0, 3)):
        msg.target_system = draw(st.integers(0, 255))
    if msg.get_type().startswith("COMMAND") and draw(st.integers(0, 4)):
        msg.command = draw(st.sampled_from(commands))
    if hasattr(msg, "param_id") and draw(st.booleans()):
        msg.param_id = draw(st.sampled_from(PARAM_NAMES))
    return msg


SUPPORTED = _supported_commands()


def finite_control_step(node: AutopilotNode, t_us: int) -> None:
    thrust = node.vehicle.on_sensors(t_us, HOVER)
    if thrust is not None:
        assert all(math.isfinite(float(x)) for x in np.ravel(thrust)), thrust


@pytest.mark.parametrize("situation", ["disarmed", "armed", "taking off"])
@given(messages=st.lists(handled_messages(SUPPORTED), min_size=1, max_size=6))
def test_handlers_never_raise_replies_pack_and_the_vehicle_flies_on(situation, messages):
    node = _node(situation)
    try:
        t_us = 10 * TS_US
        for msg in messages:
            replies = getattr(node.handlers, f"on_{msg.get_type()}")(msg)
            if msg.get_type() in ("COMMAND_LONG", "COMMAND_INT") and node.handlers._for_us(msg):
                acks = [r for r in replies if r.get_type() == "COMMAND_ACK"]
                assert len(acks) == 1 and acks[0].command == msg.command, replies
            node.send(replies)                      # packs every reply (no link: nothing sent)
            node.send(node.handlers.poll())
            for _ in range(2):
                finite_control_step(node, t_us)
                t_us += TS_US
            node._send_events()                     # STATUSTEXT of refusals pack too
    finally:
        node.close()
