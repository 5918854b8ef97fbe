"""Three vehicles flown at once: one MAVSDK 4.x instance and one QGroundControl-style link.

The fleet (``python -m sim --count 3``, ``python -m autopilot --count 3``) runs on free ports:
every vehicle sends to one ground-station port (in place of 14550) and to its own API port
(in place of 14540 + I). One ``Mavsdk`` instance has a connection on each API port and sees
three systems (mavsdk-contract.md: one instance, several systems); it flies systems 1 and
2, each to its own point. A pymavlink link on the shared ground-station port, as
QGroundControl's, sees all three and flies system 3 to a third point with QGC's commands
(arm, NAV_TAKEOFF at an AMSL altitude, DO_REPOSITION). The simulator's true trajectory of
each vehicle (its own local frame around its own home) must end at that vehicle's point.
"""

from __future__ import annotations

import asyncio
import math
import threading
import time

from tests.estimate_bounds import estimate_bound

from .common import M
from .fleet_support import FleetQgc, start_fleet  # noqa: F401 (the fixture)
from .mavsdk_support import CONNECT_TIMEOUT_S, eventually, ned_offset_m, offset_latlon, read_record, run

SPEED = "5"
FLOW_TIMEOUT_S = 120.0
CLIMB_M = 3.0
TARGETS_NE_M = {1: (6.0, 0.0), 2: (0.0, -6.0), 3: (-5.0, 4.0)}     # each vehicle's own point


def _home(sitl, sysid: int) -> tuple[float, float, float]:
    lat, lon, alt = (float(v) for v in sitl.options.vehicle_homes()[sysid - 1].split(","))
    return lat, lon, alt


class QgcPilot(threading.Thread):
    """The QGC-style link: waits for the three heartbeats, then flies system 3 to its point
    while it keeps reading everything (the latest GLOBAL_POSITION_INT of each system)."""

    def __init__(self, sitl):
        super().__init__(daemon=True)
        self.sitl, self.qgc = sitl, FleetQgc(sitl.fleet[0].gcs_remote[1])
        self.error: BaseException | None = None
        self.done = threading.Event()
        self.stop = threading.Event()

    def run(self) -> None:
        try:
            self.fly()
        except BaseException as exc:        # noqa: BLE001 - reported by the test
            self.error = exc
        finally:
            self.done.set()
        while not self.stop.is_set():
            self.qgc.pump()

    def fly(self) -> None:
        q = self.qgc
        q.wait_for_vehicles((1, 2, 3))
        lat0, lon0, alt0 = _home(self.sitl, 3)
        assert q.command(3, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
        ack = q.command(3, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt0 + CLIMB_M)
        assert ack.result == M.MAV_RESULT_ACCEPTED
        q.recv("GLOBAL_POSITION_INT", 3, 30.0, lambda m: m.relative_alt / 1000 > CLIMB_M - 0.3)
        lat, lon = offset_latlon(*TARGETS_NE_M[3], lat0, lon0)
        q.mav.command_int_send(3, 1, M.MAV_FRAME_GLOBAL, M.MAV_CMD_DO_REPOSITION, 0, 0, -1,
                               M.MAV_DO_REPOSITION_FLAGS_CHANGE_MODE, 0, math.nan,
                               int(lat * 1e7), int(lon * 1e7), alt0 + CLIMB_M)
        ack = q.recv("COMMAND_ACK", 3, 5.0, lambda m: m.command == M.MAV_CMD_DO_REPOSITION)
        assert ack.result == M.MAV_RESULT_ACCEPTED

        def arrived(m) -> bool:
            n, e = ned_offset_m(lat, lon, m.lat / 1e7, m.lon / 1e7)
            return math.hypot(n, e) < 0.5 and abs(m.vx) + abs(m.vy) < 30     # cm/s
        q.recv("GLOBAL_POSITION_INT", 3, 40.0, arrived)


async def mavsdk_flight(sitl) -> dict[int, tuple[float, float]]:
    """One Mavsdk instance, a connection on each vehicle's API port: systems 1 and 2 flown to
    their points; returns where its telemetry saw each at the end (NE m from its home)."""
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    cfg = Configuration.create_with_component_type(ComponentType.GROUND_STATION)
    async with Mavsdk(cfg) as m:
        for ep in sitl.fleet:
            await m.add_any_connection(ep.api_url)

        async def three_systems():
            found = {}
            for system in await m.get_systems():
                if await system.has_autopilot() and await system.is_connected():
                    found[await system.get_system_id()] = system
            return found if len(found) == 3 else None
        systems = await eventually(three_systems, CONNECT_TIMEOUT_S, "three systems on one Mavsdk")
        assert sorted(systems) == [1, 2, 3]

        async def fly(sysid: int):
            system = systems[sysid]
            action, telemetry = ActionAsync(system), TelemetryAsync(system)

            async def healthy():
                h = await telemetry.health()
                return h.is_global_position_ok and h.is_home_position_ok
            await eventually(healthy, 20.0, f"system {sysid} healthy")
            home = await eventually(lambda: _home_seen(telemetry), 10.0, f"system {sysid} home")
            lat0, lon0, alt0 = _home(sitl, sysid)
            assert math.isclose(home.latitude_deg, lat0, abs_tol=1e-7), (sysid, home)
            await action.arm()
            await action.takeoff()
            await eventually(lambda: _above(telemetry, 2.0), 30.0, f"system {sysid} airborne")
            lat, lon = offset_latlon(*TARGETS_NE_M[sysid], lat0, lon0)
            await action.goto_location(lat, lon, alt0 + CLIMB_M, 0)

            async def arrived():
                p = await telemetry.position()
                n, e = ned_offset_m(lat, lon, p.latitude_deg, p.longitude_deg)
                v = (await telemetry.position_velocity_ned()).velocity
                return (math.hypot(n, e, p.absolute_altitude_m - alt0 - CLIMB_M) < 0.7
                        and math.hypot(v.north_m_s, v.east_m_s, v.down_m_s) < 0.3)
            await eventually(arrived, 40.0, f"system {sysid} at its point")
            p = await telemetry.position()
            return sysid, ned_offset_m(lat0, lon0, p.latitude_deg, p.longitude_deg)
        return dict(await asyncio.gather(fly(1), fly(2)))


async def _home_seen(telemetry):
    home = await telemetry.home()
    return home if math.isfinite(home.latitude_deg) and home.latitude_deg != 0.0 else None


async def _above(telemetry, alt_m: float) -> bool:
    return (await telemetry.position()).relative_altitude_m > alt_m


def test_three_vehicles_each_to_its_own_point_with_one_mavsdk_and_one_qgc_link(start_fleet, tmp_path):  # noqa: F811
    sitl = start_fleet(3, speed=SPEED, record=tmp_path / "truth.csv")
    assert [ep.sysid for ep in sitl.fleet] == [1, 2, 3]
    assert len({ep.gcs_remote for ep in sitl.fleet}) == 1 and len({ep.api_remote for ep in sitl.fleet}) == 3
    pilot = QgcPilot(sitl)
    pilot.start()
    try:
        seen = run(mavsdk_flight(sitl), FLOW_TIMEOUT_S)
        assert pilot.done.wait(FLOW_TIMEOUT_S), "the QGC-style flight of system 3 did not finish"
        assert pilot.error is None, pilot.error
        time.sleep(0.5)                              # the QGC link keeps reading meanwhile
        latest = {s: pilot.qgc.latest[s]["GLOBAL_POSITION_INT"] for s in (1, 2, 3)}
    finally:
        pilot.stop.set()
        pilot.join(2.0)
        sitl.stop()                                  # flushes the records
    for sysid, (n, e) in seen.items():               # MAVSDK's view
        assert math.dist((n, e), TARGETS_NE_M[sysid]) < 0.7, (sysid, n, e)
    for sysid, msg in latest.items():                # the QGC link's view of every vehicle
        lat0, lon0, _ = _home(sitl, sysid)
        n, e = ned_offset_m(lat0, lon0, msg.lat / 1e7, msg.lon / 1e7)
        assert math.dist((n, e), TARGETS_NE_M[sysid]) < 1.0, (sysid, n, e)
    for k, sysid in enumerate((1, 2, 3)):             # the truth, in each vehicle's own frame
        rows = read_record(sitl.options.vehicle_record(k))
        last = rows[-1]
        north, east = TARGETS_NE_M[sysid]
        # each vehicle flies its estimate: the truth is within the tolerance plus its GPS
        # receiver's error (vehicle k's sensors have seed k: tests/estimate_bounds.py)
        bound_h, bound_v = estimate_bound(k)
        err_h = math.dist((last["north"], last["east"]), (north, east))
        err_v = abs(-last["down"] - CLIMB_M)
        assert err_h < 0.7 + bound_h and err_v < 0.7 + bound_v, (
            f"system {sysid}: true position {last} is {err_h:.2f} m (horizontal), "
            f"{err_v:.2f} m (vertical) from its point")
        assert max(-r["down"] for r in rows) < CLIMB_M + 1.0 + bound_v, sysid
