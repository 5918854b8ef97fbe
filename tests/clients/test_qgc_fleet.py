"""QGroundControl's discovery of several vehicles on its one UDP link, replayed.

Three vehicles of a fleet send to one ground-station port; a QGC-style client (255/190,
GCS heartbeat at 1 Hz) sees a HEARTBEAT from each system id (QGC creates one vehicle per
system id with compid 1: gcs-expectations.md §5.1) and runs its connect sequence with each
(AUTOPILOT_VERSION, AVAILABLE_MODES, PARAM_REQUEST_LIST, mission download; §5.3). The client
sends every request to all three (one link), so each answer must come from the system
asked, and the other two must not answer it."""

from __future__ import annotations

import math

import pytest

from airframes import load_airframe
from autopilot.params import ParamStore
from tests.estimate_bounds import estimate_bound

from .common import CLIENT_SPEED, M
from .fleet_support import FleetQgc, start_fleet  # noqa: F401 (the fixture)

SYSIDS = (1, 2, 3)
HOLD = 0x03040000


@pytest.fixture
def fleet_qgc(start_fleet):  # noqa: F811
    sitl = start_fleet(3, speed=CLIENT_SPEED)
    assert len({ep.gcs_remote for ep in sitl.fleet}) == 1          # one port for all
    qgc = FleetQgc(sitl.fleet[0].gcs_remote[1])
    qgc.wait_for_vehicles(SYSIDS)
    return sitl, qgc


def _answers_of_others(seen, kind: str, asked: int) -> list:
    return [m for m in seen if m.get_type() == kind and m.get_srcSystem() != asked]


def test_qgc_discovers_each_vehicle_and_connects_to_each_by_system_id(fleet_qgc):
    sitl, qgc = fleet_qgc
    assert [ep.sysid for ep in sitl.fleet] == list(SYSIDS)
    for sysid in SYSIDS:
        hb = qgc.latest[sysid]["HEARTBEAT"]
        assert hb.autopilot == M.MAV_AUTOPILOT_PX4 and hb.type == M.MAV_TYPE_QUADROTOR and hb.custom_mode == HOLD
    n_params = len(ParamStore(load_airframe("starmac")))

    for sysid in SYSIDS:
        seen: list = []
        # 1. AUTOPILOT_VERSION: the ACK and the message from the system asked, to 255/190
        ack = qgc.command(sysid, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION, seen=seen)
        assert ack.result == M.MAV_RESULT_ACCEPTED and (ack.target_system, ack.target_component) == (255, 190)
        version = qgc.recv("AUTOPILOT_VERSION", sysid, 2.0, seen=seen)
        assert version.capabilities & M.MAV_PROTOCOL_CAPABILITY_MAVLINK2

        # 2. AVAILABLE_MODES, first index
        ack = qgc.command(sysid, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AVAILABLE_MODES, 1, seen=seen)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        assert qgc.recv("AVAILABLE_MODES", sysid, 2.0, lambda m: m.mode_index == 1, seen=seen).number_modes > 5

        # 3. PARAM_REQUEST_LIST to component 0 of this system: every index, from it alone
        qgc.mav.param_request_list_send(sysid, 0)
        values = {}
        while len(values) < n_params:
            p = qgc.recv("PARAM_VALUE", sysid, 5.0, seen=seen)
            assert p.param_count == n_params and p.get_srcComponent() == 1
            values[p.param_index] = p
        assert sorted(values) == list(range(n_params))

        # 4. mission download (type 0), then fence and rally: nothing stored, no error
        qgc.mav.mission_request_list_send(sysid, 1, 0)
        count = qgc.recv("MISSION_COUNT", sysid, 2.0, lambda m: m.mission_type == 0, seen=seen)
        assert count.count == 0 and (count.target_system, count.target_component) == (255, 190)
        qgc.mav.mission_ack_send(sysid, 1, M.MAV_MISSION_ACCEPTED, 0)
        for kind in (1, 2):
            qgc.mav.mission_request_list_send(sysid, 1, kind)
            assert qgc.recv("MISSION_COUNT", sysid, 2.0, lambda m: m.mission_type == kind, seen=seen).count == 0

        # nobody else answered what this system was asked (the others' telemetry flows on)
        for kind in ("COMMAND_ACK", "AUTOPILOT_VERSION", "AVAILABLE_MODES", "PARAM_VALUE", "MISSION_COUNT"):
            assert not _answers_of_others(seen, kind, sysid), (kind, sysid)


def test_a_parameter_set_reaches_only_the_vehicle_addressed_and_each_reports_its_own_home(fleet_qgc):
    sitl, qgc = fleet_qgc
    name = b"MIS_TAKEOFF_ALT"
    default = ParamStore(load_airframe("starmac")).get("MIS_TAKEOFF_ALT")
    seen: list = []
    qgc.mav.param_set_send(2, 1, name, default + 1.5, M.MAV_PARAM_TYPE_REAL32)   # QGC's editor, to 2
    echo = qgc.recv("PARAM_VALUE", 2, 3.0, lambda m: m.param_id == name.decode(), seen=seen)
    assert echo.param_value == pytest.approx(default + 1.5)
    assert not _answers_of_others(seen, "PARAM_VALUE", 2)
    for sysid, expected in ((1, default), (2, default + 1.5), (3, default)):
        qgc.mav.param_request_read_send(sysid, 1, name, -1)
        value = qgc.recv("PARAM_VALUE", sysid, 3.0, lambda m: m.param_id == name.decode())
        assert value.param_value == pytest.approx(expected), sysid

    homes = sitl.options.vehicle_homes()
    for k, (sysid, home) in enumerate(zip(SYSIDS, homes)):
        bound_h, bound_v = estimate_bound(k)              # vehicle k's sensors have seed k
        lat, lon, alt = (float(v) for v in home.split(","))
        h = qgc.recv("HOME_POSITION", sysid, 5.0)
        assert h.latitude / 1e7 == pytest.approx(lat, abs=1e-7) and h.longitude / 1e7 == pytest.approx(lon, abs=1e-7)
        pos = qgc.recv("GLOBAL_POSITION_INT", sysid, 5.0)
        # where the vehicle's estimate puts it: home, within the GPS receiver's error
        tol_deg = bound_h / 111_000.0
        assert math.isclose(pos.lat / 1e7, lat, abs_tol=tol_deg)
        assert math.isclose(pos.lon / 1e7, lon, abs_tol=tol_deg / math.cos(math.radians(lat)))
        assert pos.alt / 1000 == pytest.approx(alt, abs=0.5 + bound_v)
    assert len({h for h in homes}) == 3                  # three places, told apart on the map
