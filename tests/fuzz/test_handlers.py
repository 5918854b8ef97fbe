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
from hypothesis import event, given
from hypothesis import strategies as st

from airframes import load_airframe
from autopilot.core import VehicleState
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.handlers import GcsHandlers
from autopilot.mavlink.node import AutopilotNode, NodeConfig
from autopilot.mavlink.signing import MAX_TIMESTAMP, Signing, load_key, now_timestamp, write_key
from autopilot.params import ParamStore
from autopilot.vehicle import Vehicle

from .frames import addressed, frame, payloads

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


# -- SETUP_SIGNING (handled by the node's signing, not GcsHandlers) -------------------------------
SETUP = mav.MAVLink_setup_signing_message
KEY = bytes(range(32))


@given(policy=st.sampled_from(["require", "accept", "off"]), bind=st.sampled_from(["127.0.0.1", "0.0.0.0"]),
       have_key=st.booleans(), signer=st.sampled_from([None, "ours", "other"]), payload=payloads(SETUP),
       target=st.sampled_from([0, 1, 7]))
def test_setup_signing_never_raises_and_installs_only_where_allowed(
        tmp_path_factory, policy, bind, have_key, signer, payload, target):
    key_file = tmp_path_factory.mktemp("key") / "vehicle.key"
    if have_key:
        write_key(key_file, KEY)
    signing = Signing(key_file)
    link = signing.link("gcs", policy, bind, 1, 1)
    packer = mav.MAVLink(None, srcSystem=255, srcComponent=190)
    if signer is not None:
        packer.signing.secret_key = KEY if signer == "ours" else bytes(32)[:-1] + b"\x05"
        packer.signing.sign_outgoing, packer.signing.timestamp = True, now_timestamp()
    fields = SETUP.unpacker.unpack(payload)
    payload = SETUP.unpacker.pack(fields[0], target, *fields[2:])       # target_system
    msg = link.parser().parse_char(frame(SETUP, payload, packer))
    if msg is None or msg.get_type() != "SETUP_SIGNING":
        return                                      # dropped by the link's policy: nothing to do
    signing.setup(link, msg)
    [said] = signing.take_events()
    new_key = bytes(msg.secret_key)
    allowed = (policy != "off" and target in (0, 1) and any(new_key)
               and msg.initial_timestamp < MAX_TIMESTAMP
               and (msg.get_signed() or (not have_key and bind == "127.0.0.1")))
    event("installed" if allowed else "refused")
    assert (load_key(key_file) == new_key) == allowed or (have_key and new_key == KEY), said
    assert said.text.startswith("Signing key" if allowed else "SETUP_SIGNING refused"), said
    if allowed:
        assert link.signs and link.signing.secret_key == new_key
        beat = mav.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3)
        link.sign(beat.pack(mav.MAVLink(None, 1, 1)), beat.crc_extra)        # in range
