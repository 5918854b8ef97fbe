"""Every writable parameter, set over MAVLink, reaches the object that uses it at once.

Each PARAM_SET goes through the real adapter (an :class:`AutopilotNode` on ephemeral loopback
ports, fed pymavlink-encoded frames) to a vehicle flying against the simulator in this
process. After the PARAM_VALUE echo, the consumer of the parameter must already hold the new
value: no command handled after the echo may see a stale one.
"""

from __future__ import annotations

import math
import select
import socket

import numpy as np
import pytest

from airframes import load_airframe
from autopilot.core import Loop, VehicleState
from autopilot.core.lead import NoLead
from autopilot.core.limits import sigma
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.node import AutopilotNode, NodeConfig
from autopilot.mavlink.param_protocol import int32_to_float
from autopilot.estimation import EstimatorConfig
from autopilot.params import ParamStore
from autopilot.params.definitions import GCS_ONLY, SIM_PREFIX
from autopilot.vehicle import Vehicle
from sim import Simulator
from verification.run import vehicle_state

EPS = {"eps_yw": Loop.ANGULAR_MOMENTUM, "eps_eta": Loop.ATTITUDE, "eps_vI": Loop.VELOCITY,
       "eps_zeta": Loop.POSITION}


def _in_force(node: AutopilotNode, target: str):
    """The value the object that uses ``target`` holds now."""
    v = node.vehicle
    if target in EPS:
        return v.monitor.loops[EPS[target]].eps_min
    if target == "window_s":
        return v.monitor.loops[Loop.POSITION].window_s
    if target == "sector_rate_hz":
        interval = node.scheduler.streams["SECTOR_STABILITY_STATUS"].interval_us
        return 1e6 / interval if interval else 0.0
    if target == "gain_guard":                                  # read from the table at each use
        return int(v.params.by_target(target))
    if target == "state_source":
        return int(v.uses_estimator)
    if target == "lead_enabled":
        return int(not isinstance(v.controller.lead, NoLead))
    for d in v.params.definitions:                          # SIM_*: pushed to the simulator
        if d.target == target and d.name.startswith(SIM_PREFIX):
            return node.hil.params_sent.get(d.name)
    estimator = getattr(v, "estimator", None)
    for config in (v.controller.config, v.navigator.config, v.geofence.config, v.navigator.manual_config,
                   v.commander.config, getattr(estimator, "config", None)):
        if hasattr(config, target):
            return getattr(config, target)
    raise AssertionError(f"no consumer known for {target!r}: add it to _in_force")


class Flying:
    """A vehicle hovering against the simulator in this process, behind the real adapter."""

    def __init__(self, airframe: str = "starmac", start_down_m: float = -2.0):
        af = load_airframe(airframe)
        self.sim = Simulator(af, initial_position_ned_m=(0.0, 0.0, start_down_m),
                             start_hovering=start_down_m < 0)
        local = ("127.0.0.1", 0)
        self.node = AutopilotNode(Vehicle(ParamStore(af)), NodeConfig(
            hil_address=("127.0.0.1", 9), links=[("gcs", local, None)]))
        self.vehicle = self.node.vehicle
        self.Ts_us = round(af.control.Ts_s * 1e6)
        self.t_us = 0
        self.client = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser = mav.MAVLink(None)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(1.0)

    def close(self) -> None:
        self.sock.close()
        self.node.close()

    def state(self) -> VehicleState:
        return vehicle_state(self.sim.measured_signals()[0])

    def step(self, n: int = 1):
        for _ in range(n):
            thrust = self.vehicle.on_sensors(self.t_us, self.state())
            self.sim.advance([0.0] * 4 if thrust is None else thrust, self.Ts_us * 1e-6)
            self.t_us += self.Ts_us
        return self.vehicle.output

    def send(self, *messages) -> list:
        """The frames as one UDP datagram to the vehicle's ground-station port, handled as
        the node's loop handles a readable socket; the replies it sent back."""
        link = self.node.links[0]
        self.sock.sendto(b"".join(m.pack(self.client) for m in messages), link.local)
        select.select([link.sock], [], [], 1.0)
        self.node._on_gcs(link)
        link.flush()
        replies = []
        while True:
            try:
                data = self.sock.recv(65535)
            except (TimeoutError, socket.timeout):
                return replies
            replies += [m for m in self.parser.parse_buffer(data) or []
                        if m.get_type() in ("PARAM_VALUE", "COMMAND_ACK", "STATUSTEXT")]
            self.sock.settimeout(0.05)

    def set_param(self, name: str, value) -> list:
        d = self.vehicle.params.definition(name)
        wire, kind = ((int32_to_float(int(value)), mav.MAV_PARAM_TYPE_INT32) if d.type is int
                      else (float(value), mav.MAV_PARAM_TYPE_REAL32))
        return self.send(mav.MAVLink_param_set_message(1, 1, name.encode(), wire, kind))

    def take_off(self) -> None:
        self.step()
        assert self.vehicle.arm() is None
        self.step(50)


@pytest.fixture
def flying():
    f = Flying()
    f.take_off()
    yield f
    f.close()


def _new_value(d):
    """A value inside the parameter's range, different from its default."""
    if d.type is int:
        return d.max if d.default != d.max else d.min
    low, high = float(d.min), float(d.max)
    candidate = d.default * 1.25 if d.default else (low + high) / 2
    if not low <= candidate <= high:
        candidate = (d.default + (high if high - d.default > d.default - low else low)) / 2
    return float(np.float32(candidate))


def test_every_writable_parameter_is_in_force_after_its_echo(flying):
    store = flying.vehicle.params
    writable = [d for d in store.definitions if d.target not in (GCS_ONLY, "state_source")]
    if not hasattr(flying.vehicle, "estimator"):    # until issue 12 wires the estimator in
        writable = [d for d in writable if d.target not in EstimatorConfig.field_names()]
    assert writable
    flying.vehicle.params.set("SEC_GAIN_GUARD", 0)          # gains are guarded by the monitor
    flying.vehicle.on_param_change("SEC_GAIN_GUARD", 0)
    for d in writable:
        value = _new_value(d)
        replies = flying.set_param(d.name, value)
        echo = [m for m in replies if m.get_type() == "PARAM_VALUE"]
        assert echo and store.get(d.name) == pytest.approx(value, rel=1e-6), d.name
        assert _in_force(flying.node, d.target) == pytest.approx(value, rel=1e-6), (
            f"{d.name} set to {value} but its consumer still holds {_in_force(flying.node, d.target)}")
        flying.step()                                       # and the vehicle flies on


def test_lead_en_changed_in_flight_bypasses_the_lead_compensator(flying):
    before = flying.step()
    mix = flying.vehicle.controller.mixer.mix
    lead_on = sigma(mix(before.Gamma_c_frd_Nm, before.T_c_N), flying.vehicle.config.Tmax_N)[0]
    assert not np.allclose(before.thrust_cmd_N, lead_on), "the lead should shape the command"
    flying.set_param("LEAD_EN", 0)
    assert isinstance(flying.vehicle.controller.lead, NoLead)
    out = flying.step()
    expected = sigma(mix(out.Gamma_c_frd_Nm, out.T_c_N), flying.vehicle.config.Tmax_N)[0]
    np.testing.assert_allclose(out.thrust_cmd_N, expected, rtol=1e-12)
    flying.set_param("LEAD_EN", 1)
    assert not isinstance(flying.vehicle.controller.lead, NoLead)
    flying.step(20)
    assert math.isfinite(float(np.sum(flying.vehicle.output.thrust_cmd_N)))


def test_a_takeoff_in_the_same_datagram_as_its_altitude_uses_the_new_altitude():
    f = Flying(start_down_m=0.0)
    try:
        f.step()
        set_alt = mav.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 5.0, mav.MAV_PARAM_TYPE_REAL32)
        arm = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_COMPONENT_ARM_DISARM, 0,
                                               1, 0, 0, 0, 0, 0, 0)
        takeoff = mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0,
                                                   math.nan, math.nan, math.nan, math.nan)
        replies = f.send(set_alt, arm, takeoff)
        assert [m.result for m in replies if m.get_type() == "COMMAND_ACK"] == [0, 0]
        f.step(int(8.0e6 / f.Ts_us))
        climbed_to = -float(f.sim.truth().position_ned_m[2])
        assert climbed_to == pytest.approx(5.0, abs=0.3), f"took off to {climbed_to:.2f} m, not 5 m"
    finally:
        f.close()
