"""QGroundControl's connect sequence (InitialConnectStateMachine), replayed by a test client.

The client is 255/190 and sends a GCS HEARTBEAT at 1 Hz, as QGC does; every request goes
to component 1 (gcs-expectations.md §5.3)."""

from __future__ import annotations

import math
import struct
import time

import pytest

from airframes import load_airframe
from autopilot.params import ParamStore
from mavkit.geo import PX4_SITL_HOME

from .common import SHARED_SPEED, M, QgcLink

PX4_MODES = {"Hold": 0x03040000, "Mission": 0x04040000, "Return": 0x05040000,
             "Land": 0x06040000, "Takeoff": 0x02040000}
NOT_SELECTABLE = 2                      # MAV_MODE_PROPERTY_NOT_USER_SELECTABLE


class Qgc(QgcLink):
    """A pymavlink link that behaves like QGC: 255/190, a GCS heartbeat every second."""

    def __init__(self, port: int):
        super().__init__(port)
        self.vehicle_heartbeat = self.recv("HEARTBEAT", 20, lambda m: m.get_srcComponent() == 1)

    def recv(self, kind, timeout_s: float = 5.0, condition=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            self.heartbeat()
            msg = self.conn.recv_match(type=kind, blocking=True, timeout=0.2)
            if msg is not None and msg.get_srcSystem() == 1 and condition(msg):
                return msg
        raise AssertionError(f"no {kind} within {timeout_s} s")

    def request_message(self, msgid: int, param2: float = 0.0):
        self.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, msgid, param2, 0, 0, 0, 0, 0)
        return self.recv("COMMAND_ACK", 3.0, lambda m: m.command == M.MAV_CMD_REQUEST_MESSAGE)


@pytest.fixture
def qgc(shared_sitl):
    ep = shared_sitl(speed=SHARED_SPEED).endpoints
    return Qgc(ep.gcs_remote[1])


def test_qgc_connect_sequence(qgc):
    hb = qgc.vehicle_heartbeat
    assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.type == M.MAV_TYPE_QUADROTOR
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert qgc.conn.mavlink20()

    # 1. AUTOPILOT_VERSION
    t0 = time.monotonic()
    ack = qgc.request_message(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION)
    assert ack.result == M.MAV_RESULT_ACCEPTED and ack.target_system == 255 and ack.target_component == 190
    version = qgc.recv("AUTOPILOT_VERSION", 1.0)
    caps = version.capabilities
    for bit in ("MISSION_INT", "COMMAND_INT", "MAVLINK2", "PARAM_ENCODE_BYTEWISE",
                "SET_POSITION_TARGET_LOCAL_NED", "SET_POSITION_TARGET_GLOBAL_INT", "MISSION_FENCE",
                "MISSION_RALLY"):
        assert caps & getattr(M, f"MAV_PROTOCOL_CAPABILITY_{bit}"), bit
    sw = version.flight_sw_version
    assert (sw >> 24, (sw >> 16) & 0xFF, (sw >> 8) & 0xFF) >= (1, 4, 1)
    assert sw & 0xFF != 255                 # not OFFICIAL: no update nag

    # 2. AVAILABLE_MODES by index until mode_index >= number_modes
    modes = {}
    index, count = 1, None
    while True:
        ack = qgc.request_message(M.MAVLINK_MSG_ID_AVAILABLE_MODES, index)
        assert ack.result == M.MAV_RESULT_ACCEPTED, index
        mode = qgc.recv("AVAILABLE_MODES", 1.0, lambda m: m.mode_index == index)
        count = mode.number_modes if count is None else count
        assert mode.number_modes == count
        modes[mode.mode_name] = mode
        if mode.mode_index >= mode.number_modes:
            break
        index += 1
        assert index <= 32
    assert len(modes) == count
    for name, custom in PX4_MODES.items():
        assert name in modes, (name, sorted(modes))
        assert modes[name].custom_mode == custom, name
    for name in ("Takeoff", "Land"):
        assert modes[name].properties & NOT_SELECTABLE, name
    for name in ("Hold", "Mission", "Return"):
        assert not modes[name].properties & NOT_SELECTABLE, name
    assert len({m.custom_mode for m in modes.values()}) == count

    # 3. COMPONENT_METADATA, then COMPONENT_INFORMATION: UNSUPPORTED, promptly
    for msgid in (397, 395):
        sent = time.monotonic()
        ack = qgc.request_message(msgid)
        assert ack.result == M.MAV_RESULT_UNSUPPORTED and time.monotonic() - sent < 1.0, msgid

    # 4. PARAM_REQUEST_LIST to component 0: every index, the right count, byte-wise integers
    qgc.mav.param_request_list_send(1, 0)
    values = {}
    total = None
    deadline = time.monotonic() + 10
    while (total is None or len(values) < total) and time.monotonic() < deadline:
        p = qgc.recv("PARAM_VALUE", 5.0)
        assert p.get_srcComponent() == 1
        total = p.param_count if total is None else total
        assert p.param_count == total and 0 <= p.param_index < total
        values[p.param_index] = p
    assert total and sorted(values) == list(range(total))
    store = ParamStore(load_airframe("starmac"))
    # what `python -m autopilot` sets at start: the estimator, the WMM declination at home
    from mavkit.geomag import declination_deg
    store.set("EST_SOURCE", 1)
    store.set("EKF2_MAG_DECL", round(declination_deg(*PX4_SITL_HOME), 3))
    assert len(store) == total
    by_name = {p.param_id: p for p in values.values()}
    ints = [d for d in store.definitions if d.type is int]
    assert ints
    for d in ints:
        p = by_name[d.name]
        assert p.param_type == M.MAV_PARAM_TYPE_INT32, d.name
        assert struct.unpack("<i", struct.pack("<f", p.param_value))[0] == store.get(d.name), d.name
    floats = [d for d in store.definitions if d.type is float]
    for d in floats:
        p = by_name[d.name]
        assert p.param_type == M.MAV_PARAM_TYPE_REAL32 and p.param_value == pytest.approx(store.get(d.name))
    for name in ("SYS_AUTOSTART", "CAL_GYRO0_ID", "CAL_ACC0_ID", "COM_RC_IN_MODE"):
        assert struct.unpack("<i", struct.pack("<f", by_name[name].param_value))[0] != 0, name

    # 5. mission download (type 0): count, items, our final ACK
    qgc.mav.mission_request_list_send(1, 1, 0)
    count_msg = qgc.recv("MISSION_COUNT", 1.5, lambda m: m.mission_type == 0)
    for seq in range(count_msg.count):
        qgc.mav.mission_request_int_send(1, 1, seq, 0)
        item = qgc.recv("MISSION_ITEM_INT", 0.5, lambda m: m.seq == seq)
        assert item.mission_type == 0
    qgc.mav.mission_ack_send(1, 1, M.MAV_MISSION_ACCEPTED, 0)

    # 6, 7. fence and rally (the capability bits are set): nothing stored yet, no error
    for kind in (1, 2):
        qgc.mav.mission_request_list_send(1, 1, kind)
        assert qgc.recv("MISSION_COUNT", 1.5, lambda m: m.mission_type == kind).count == 0
    assert time.monotonic() - t0 < 20


def test_qgc_set_mode_and_streamed_telemetry(qgc):
    # SET_MODE (message 11), as the toolbar does: reflected in the next heartbeat
    base = qgc.vehicle_heartbeat.base_mode | M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    qgc.mav.set_mode_send(1, base, PX4_MODES["Hold"])
    hb = qgc.recv("HEARTBEAT", 3.0, lambda m: m.get_srcComponent() == 1)
    assert hb.custom_mode == PX4_MODES["Hold"]
    assert qgc.conn.flightmode == "LOITER"

    state = qgc.recv("EXTENDED_SYS_STATE", 5.0)
    assert state.landed_state == M.MAV_LANDED_STATE_ON_GROUND
    pos = qgc.recv("GLOBAL_POSITION_INT", 5.0)
    lat0, lon0, alt0 = PX4_SITL_HOME
    assert math.isfinite(pos.alt) and pos.alt / 1000 == pytest.approx(alt0, abs=1.0)
    assert pos.lat / 1e7 == pytest.approx(lat0, abs=1e-4) and pos.lon / 1e7 == pytest.approx(lon0, abs=1e-4)
    home = qgc.recv("HOME_POSITION", 5.0)
    assert home.altitude / 1000 == pytest.approx(alt0) and home.latitude / 1e7 == pytest.approx(lat0)
    status = qgc.recv("SYS_STATUS", 5.0)
    prearm = M.MAV_SYS_STATUS_PREARM_CHECK
    assert status.onboard_control_sensors_present & prearm
    assert status.onboard_control_sensors_enabled & prearm
    assert status.onboard_control_sensors_health & prearm     # ready to fly on the ground
    gps = qgc.recv("GPS_RAW_INT", 5.0)
    assert gps.fix_type >= 3
