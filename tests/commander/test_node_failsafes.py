"""The failsafes and failure injection through the real MAVLink adapter, in one process.

An :class:`AutopilotNode` on ephemeral loopback ports, lockstepped by hand against the real
simulator: this test plays the simulator's end of the HIL link (ODOMETRY and BATTERY_STATUS
frames in, the answer and the world commands out) and a ground station with pymavlink-encoded
frames. Deterministic: every datagram is handled when the test says so.
"""

from __future__ import annotations

import math
import select
import socket

import pytest

from mavkit import sim_params
from autopilot.mavlink.dialect import mavlink as mav
from autopilot.mavlink.node import AutopilotNode, NodeConfig
from autopilot.navigator.modes import FlightMode, px4_custom_mode

from .sim_vehicle import GPS_OFF, SimVehicle

NAN = math.nan


def _socket() -> socket.socket:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))
    s.setblocking(False)
    return s


def _drain(sock: socket.socket, parser) -> list:
    messages = []
    while True:
        try:
            data = sock.recv(65535)
        except BlockingIOError:
            return messages
        messages += [m for m in parser.parse_buffer(data) or [] if m.get_type() != "BAD_DATA"]


class Rig:
    """Simulator end + ground station around a node flying ``SimVehicle``'s vehicle."""

    def __init__(self, **params):
        self.s = SimVehicle(**params)
        self.sim_sock, self.gcs_sock = _socket(), _socket()
        self.node = AutopilotNode(self.s.vehicle, NodeConfig(
            hil_address=self.sim_sock.getsockname(),
            links=[("gcs", ("127.0.0.1", 0), self.gcs_sock.getsockname())]))
        self.sim_mav = mav.MAVLink(None, srcSystem=1, srcComponent=mav.MAV_COMP_ID_SYSTEM_CONTROL)
        self.gcs_mav = mav.MAVLink(None, srcSystem=255, srcComponent=190)
        self.sim_parser, self.gcs_parser = mav.MAVLink(None), mav.MAVLink(None)
        self.sim_parser.robust_parsing = self.gcs_parser.robust_parsing = True
        self.battery_pct: int | None = None
        self.to_sim: list = []          # everything the node sent the simulator
        self.to_gcs: list = []          # everything the node sent the ground station
        self.answered: list[int] = []   # time_usec of each HIL_ACTUATOR_CONTROLS

    def close(self) -> None:
        self.node.close()
        self.sim_sock.close()
        self.gcs_sock.close()

    def step(self, n: int = 1) -> None:
        for _ in range(n):
            s = self.s
            frames = s.odometry().pack(self.sim_mav)
            if self.battery_pct is not None and s.t_us % 100_000 == 0:
                cells = [15_000] + [65535] * 9
                frames += mav.MAVLink_battery_status_message(
                    0, 0, 1, 32767, cells, 800, 100, -1, self.battery_pct, 0, 0).pack(self.sim_mav)
            self.sim_sock.sendto(frames, self.node.hil.sock.getsockname())
            select.select([self.node.hil.sock], [], [], 1.0)
            self.node._on_hil()
            for link in self.node.links:
                link.flush()
            select.select([self.sim_sock], [], [], 1.0)
            thrust = None
            for m in _drain(self.sim_sock, self.sim_parser):
                self.to_sim.append(m)
                if m.get_type() == "HIL_ACTUATOR_CONTROLS":
                    self.answered.append(m.time_usec)
                    thrust = [c * s.vehicle.config.Tmax_N for c in m.controls[:4]]
            self.to_gcs += _drain(self.gcs_sock, self.gcs_parser)
            s.sim.advance(thrust or [0.0] * 4, s.Ts_us * 1e-6)
            s.t_us += s.Ts_us

    def gcs_send(self, *messages) -> list:
        link = self.node.links[0]
        self.gcs_sock.sendto(b"".join(m.pack(self.gcs_mav) for m in messages), link.local)
        select.select([link.sock], [], [], 1.0)
        self.node._on_gcs(link)
        link.flush()
        select.select([self.gcs_sock], [], [], 0.2)
        replies = _drain(self.gcs_sock, self.gcs_parser)
        self.to_gcs += replies
        for m in _drain(self.sim_sock, self.sim_parser):
            self.to_sim.append(m)
        return replies

    def command(self, cmd: int, *params: float) -> int | None:
        p = list(params) + [0.0] * (7 - len(params))
        replies = self.gcs_send(mav.MAVLink_command_long_message(1, 1, cmd, 0, *p))
        acks = [m.result for m in replies if m.get_type() == "COMMAND_ACK" and m.command == cmd]
        return acks[0] if acks else None

    def set_param(self, name: str, value) -> None:
        from autopilot.mavlink.param_protocol import int32_to_float
        d = self.s.vehicle.params.definition(name)
        wire, kind = ((int32_to_float(int(value)), mav.MAV_PARAM_TYPE_INT32) if d.type is int
                      else (float(value), mav.MAV_PARAM_TYPE_REAL32))
        self.gcs_send(mav.MAVLink_param_set_message(1, 1, name.encode(), wire, kind))

    def heartbeat(self) -> None:
        self.gcs_send(mav.MAVLink_heartbeat_message(mav.MAV_TYPE_GCS, mav.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))

    def of_type(self, kind: str, to=None) -> list:
        return [m for m in (self.to_gcs if to is None else to) if m.get_type() == kind]


@pytest.fixture
def rig():
    r = Rig()
    yield r
    r.close()


def test_inject_failure_is_denied_until_sys_failure_en_then_forwarded_to_the_simulator(rig):
    rig.step()
    assert rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SYSTEM_MOTOR, mav.FAILURE_TYPE_OFF, 1) \
        == mav.MAV_RESULT_DENIED
    rig.set_param("SYS_FAILURE_EN", 1)
    assert rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SENSOR_AIRSPEED, mav.FAILURE_TYPE_OFF, 0) \
        == mav.MAV_RESULT_UNSUPPORTED
    assert rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SYSTEM_MOTOR, mav.FAILURE_TYPE_OFF, 1) \
        == mav.MAV_RESULT_ACCEPTED
    assert rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SENSOR_GPS, 1.5, 0) == mav.MAV_RESULT_DENIED
    forwarded = [m for m in rig.to_sim if m.get_type() == "COMMAND_LONG"]
    assert [(m.command, m.param1, m.param2, m.param3, m.target_system, m.target_component)
            for m in forwarded] == [(420, 101, 1, 1, 1, 250)]
    rig.step()
    status = rig.of_type("FAILSAFE_STATUS")[-1]
    assert status.failure_count == 1 and status.failure_unit[0] == 101 and status.failure_instance[0] == 1
    assert any("Failure injected: motor 1 off" in m.text for m in rig.of_type("STATUSTEXT"))


def test_sim_parameters_go_to_the_simulator_at_the_first_sample_and_on_change(rig):
    rig.step()
    pushed = {m.param_id: sim_params.decode(sim_params.BY_NAME[m.param_id], m.param_value, m.param_type)
              for m in rig.of_type("PARAM_SET", rig.to_sim)}       # as the simulator reads them
    assert pushed == {"SIM_BAT_ENABLE": 1, "SIM_BAT_DRAIN": 60.0, "SIM_BAT_MIN_PCT": 50.0, "SIM_GPS_USED": 10}
    assert type(pushed["SIM_GPS_USED"]) is int
    rig.set_param("SIM_BAT_MIN_PCT", 3.0)
    last = rig.of_type("PARAM_SET", rig.to_sim)[-1]
    assert (last.param_id, last.param_value, last.target_system) == ("SIM_BAT_MIN_PCT", 3.0, 0)


def test_mavlink_signal_off_silences_the_links_both_ways_and_ok_restores_them(rig):
    rig.set_param("SYS_FAILURE_EN", 1)
    rig.step()
    rig.heartbeat()
    off = rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, mav.FAILURE_TYPE_OFF, 0)
    assert off == mav.MAV_RESULT_ACCEPTED                              # the answer still goes out
    rig.to_gcs.clear()
    rig.step(100)
    assert rig.to_gcs == []                                            # nothing out ...
    assert rig.gcs_send(mav.MAVLink_param_request_list_message(1, 1)) == []    # ... nothing in
    assert not any(m.get_type() == "COMMAND_LONG" for m in rig.to_sim)  # the simulator is not told
    ok = rig.command(mav.MAV_CMD_INJECT_FAILURE, mav.FAILURE_UNIT_SYSTEM_MAVLINK_SIGNAL, mav.FAILURE_TYPE_OK, 0)
    assert ok == mav.MAV_RESULT_ACCEPTED
    rig.step(60)
    assert rig.of_type("HEARTBEAT")


def test_an_odometry_without_gps_is_still_answered_and_the_gps_shows_unhealthy(rig):
    rig.step(5)
    rig.s.hidden = GPS_OFF
    rig.step(110)                                                      # past COM_POS_FS_DELAY
    times = [rig.s.t_us - rig.s.Ts_us * k for k in range(115, 0, -1)]
    assert rig.answered == times                                       # every step answered
    status = rig.of_type("SYS_STATUS")[-1]
    assert status.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_GPS
    assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_GPS
    assert status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_3D_GYRO
    assert not status.onboard_control_sensors_health & mav.MAV_SYS_STATUS_PREARM_CHECK
    assert rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_DENIED
    assert any(m.text == "Preflight Fail: No valid local position estimate" for m in rig.of_type("STATUSTEXT"))
    fs = rig.of_type("FAILSAFE_STATUS")[-1]
    assert fs.conditions & 256                                         # FAILSAFE_CONDITION_POSITION_INVALID


def test_the_simulators_battery_is_classified_reported_and_refuses_arming_when_critical(rig):
    rig.battery_pct = 6
    rig.step(10)
    bat = rig.of_type("BATTERY_STATUS")
    rig.gcs_send(mav.MAVLink_command_long_message(1, 1, mav.MAV_CMD_REQUEST_MESSAGE, 0,
                                                  mav.MAVLINK_MSG_ID_BATTERY_STATUS, 0, 0, 0, 0, 0, 0))
    bat = rig.of_type("BATTERY_STATUS")[-1]
    assert bat.battery_remaining == 6 and bat.voltages[0] == 15_000 and bat.current_battery == 800
    assert bat.charge_state == mav.MAV_BATTERY_CHARGE_STATE_CRITICAL
    sys = rig.of_type("SYS_STATUS")[-1]
    assert sys.battery_remaining == 6 and sys.voltage_battery == 15_000
    assert sys.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    assert rig.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_DENIED
    assert any(m.text == "Preflight Fail: Low battery" for m in rig.of_type("STATUSTEXT"))
    rig.battery_pct = None                                             # BATTERY OFF: the reports stop
    rig.step(int(5.5 / 0.02))
    rig.step(50)
    sys = rig.of_type("SYS_STATUS")[-1]
    assert sys.onboard_control_sensors_present & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    assert not sys.onboard_control_sensors_health & mav.MAV_SYS_STATUS_SENSOR_BATTERY
    assert any(m.text == "Battery unhealthy" for m in rig.of_type("STATUSTEXT"))


def test_a_gcs_loss_failsafe_shows_in_heartbeat_current_mode_and_failsafe_status():
    r = Rig(NAV_DLL_ACT=2, COM_FAIL_ACT_T=0.0)
    try:
        r.step()
        r.heartbeat()
        assert r.command(mav.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, NAN, NAN, NAN, NAN) == mav.MAV_RESULT_ACCEPTED
        assert r.command(mav.MAV_CMD_COMPONENT_ARM_DISARM, 1) == mav.MAV_RESULT_ACCEPTED
        r.step(int(8 / 0.02))
        r.to_gcs.clear()
        r.step(int(10.5 / 0.02))                                     # no heartbeat for COM_DL_LOSS_T
        hb = r.of_type("HEARTBEAT")[-1]
        assert hb.custom_mode == px4_custom_mode(FlightMode.RETURN) and hb.system_status == mav.MAV_STATE_CRITICAL
        cm = r.of_type("CURRENT_MODE")[-1]
        assert cm.custom_mode == px4_custom_mode(FlightMode.RETURN)
        assert cm.intended_custom_mode == px4_custom_mode(FlightMode.HOLD)
        fs = r.of_type("FAILSAFE_STATUS")[-1]
        assert (fs.action, fs.cause, fs.conditions & 1) == (6, 2, 1)   # RTL, GCS connection loss
        assert any(m.text == "GCS connection loss: switching to RTL" and m.severity == 2
                   for m in r.of_type("STATUSTEXT"))
    finally:
        r.close()
