"""What PX4-written test scripts expect, with the real clients (issue 16).

* Parameters PX4 scripts set before a flight are answered at once by MAVSDK 4.x and
  mavsdk-grpc: set, read back, refused with the matching ParamResult, never a time-out.
* DO_JUMP with MAVSDK's MissionRaw: a leg repeated the asked number of times (the
  simulator's true trajectory), MissionRaw's progress going back to the target, and
  ``set_current_mission_item`` onto the DO_JUMP following it without counting a repetition.
* Speeds: a mission item at 5 m/s flown at 5 m/s (MAVSDK's Mission plugin), and
  ``action.set_current_speed`` (DO_CHANGE_SPEED) likewise, on the true trajectory.
* Telemetry PX4 scripts request (HIGHRES_IMU, SCALED_IMU, ACTUATOR_OUTPUT_STATUS) after a
  takeoff sent as COMMAND_INT in the local frame (pymavlink), and UNSUPPORTED at once for a
  message the vehicle cannot send.
"""

from __future__ import annotations

import asyncio
import math
import threading
import time

import numpy as np
import pytest

from .common import ESTIMATE_V_M, M, listen, wait_until
from .mavsdk_support import HOME, eventually, first, grpc_drone, native_system, offset_latlon, run
from .test_mavsdk import native_wait_disarmed, native_wait_healthy, start, truth

FLOW_TIMEOUT_S = 120.0
ANSWER_S = 2.0               # "at once": MAVSDK's own time-out is 3 s per try, times retries


def rows_array(rows, *keys):
    return (np.array([r[k] for r in rows]) for k in keys)


def visits(north, east, point, inside_m=1.5, away_m=6.0) -> int:
    """How often the true track comes within ``inside_m`` of ``point`` after being farther
    than ``away_m`` from it (or at the start). The legs are 8 m; STARMAC's paper gains
    overshoot a waypoint by up to 3 m, which is not a new visit."""
    d = np.hypot(north - point[0], east - point[1])
    count, armed = 0, True
    for di in d:
        if armed and di < inside_m:
            count, armed = count + 1, False
        elif di > away_m:
            armed = True
    return count


# =========================================================================== parameters

# (name, kind, value): set by PX4 scripts before a flight; each has PX4's meaning or is a
# documented no-op (docs/vehicle.md, docs/params.md)
SCRIPT_PARAMS = [("EKF2_HGT_REF", "int", 1), ("SENS_BAR_AUTOCAL", "int", 0), ("COM_RCL_EXCEPT", "int", 4),
                 ("MPC_XY_P", "float", 1.2), ("MPC_XY_CRUISE", "float", 6.0),
                 ("MPC_Z_VEL_MAX_UP", "float", 2.5), ("MPC_Z_VEL_MAX_DN", "float", 1.0),
                 ("SYS_AUTOSTART", "int", 4001), ("COM_RC_IN_MODE", "int", 1), ("SYS_HAS_MAG", "int", 0)]
# refused at once: not declared (PX4's MPC_Z_P), out of range (EKF2_HGT_REF 2: range sensor)
REFUSED = [("MPC_Z_P", "float", 1.0, "DOES_NOT_EXIST"), ("EKF2_HGT_REF", "int", 2, "VALUE_OUT_OF_RANGE"),
           ("MPC_XY_CRUISE", "int", 5, "TYPE_MISMATCH")]


async def timed(call):
    """(result or the exception, seconds it took)."""
    t0 = time.monotonic()
    try:
        outcome = await call
    except Exception as error:                  # the client's ParamError
        outcome = error
    return outcome, time.monotonic() - t0


def result_name(error) -> str:
    """The ParamResult name of either generation's ParamError."""
    result = getattr(error, "result", None)
    if result is None:
        result = error._result.result             # mavsdk-grpc
    return result.name


async def check_param_flow(param):
    for name, kind, value in SCRIPT_PARAMS:
        setter = param.set_param_int if kind == "int" else param.set_param_float
        getter = param.get_param_int if kind == "int" else param.get_param_float
        outcome, took = await timed(setter(name, value))
        assert not isinstance(outcome, Exception), (name, outcome)
        assert took < ANSWER_S, (name, took)
        assert await getter(name) == pytest.approx(value), name
    assert await param.get_param_float("POS_K_ZETA") == pytest.approx(1.2)     # MPC_XY_P's value
    for name, kind, value, expected in REFUSED:
        setter = param.set_param_int if kind == "int" else param.set_param_float
        outcome, took = await timed(setter(name, value))
        assert isinstance(outcome, Exception) and result_name(outcome) == expected, (name, outcome)
        assert took < ANSWER_S, (name, took)
    # the simulator's SIM_GPS_USED: declared by the failure-injection work; until then refused
    outcome, took = await timed(param.set_param_int("SIM_GPS_USED", 10))
    assert took < ANSWER_S and (not isinstance(outcome, Exception) or result_name(outcome) == "DOES_NOT_EXIST")


@pytest.mark.parametrize("generation", ["native", "grpc"])
def test_parameters_px4_scripts_set_are_answered_at_once(shared_sitl, generation):
    sitl, ep = start(shared_sitl)

    async def flow():
        if generation == "native":
            from mavsdk.asyncio.plugins.param import ParamAsync
            async with native_system(ep.api_url) as system:
                await check_param_flow(ParamAsync(system))
        else:
            async with grpc_drone(ep.api_url) as drone:
                await check_param_flow(drone.param)

    run(flow(), FLOW_TIMEOUT_S)


# =========================================================================== DO_JUMP

A_NE_M, B_NE_M = (8.0, 0.0), (8.0, 8.0)
JUMP_ALT_M = 4.0
JUMP_SEQ = 3


def jump_mission(cls, repeat: int):
    """MissionRaw items: 0 takeoff, 1 A, 2 B, 3 DO_JUMP to 1 ``repeat`` times, 4 home, 5 land."""
    def global_item(seq, command, ne, z, p=(0.0, 1.0, 0.0, math.nan)):
        lat, lon = offset_latlon(*ne)
        return cls(seq, 6, command, int(seq == 0), 1, *p, round(lat * 1e7), round(lon * 1e7), z, 0)
    return [global_item(0, 22, (0.0, 0.0), JUMP_ALT_M, (0.0, 0.0, 0.0, math.nan)),
            global_item(1, 16, A_NE_M, JUMP_ALT_M), global_item(2, 16, B_NE_M, JUMP_ALT_M),
            cls(JUMP_SEQ, 2, 177, 0, 1, 1.0, float(repeat), 0.0, 0.0, 0, 0, 0.0, 0),
            global_item(4, 16, (0.0, 0.0), JUMP_ALT_M), global_item(5, 21, (0.0, 0.0), 0.0)]


class Reached:
    """MISSION_ITEM_REACHED seqs, recorded by a pymavlink client on the GCS link (a thread,
    so that no datagram is lost while the MAVSDK flow runs)."""

    def __init__(self, port: int):
        self.conn = listen(port, source_component=190)
        self.seqs: list[int] = []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self):
        while not self._stop.is_set():
            m = self.conn.recv_match(type="MISSION_ITEM_REACHED", blocking=True, timeout=0.2)
            if m is not None:
                self.seqs.append(m.seq)

    def stop(self) -> list[int]:
        self._stop.set()
        self._thread.join(5.0)
        self.conn.close()
        return self.seqs


async def mission_raw_vehicle(ep, body):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission_raw import MissionItem, MissionRawAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    async with native_system(ep.api_url) as system:
        mission, action, telemetry = MissionRawAsync(system), ActionAsync(system), TelemetryAsync(system)
        progress = []

        async def record_progress():
            async for p in mission.subscribe_mission_progress():
                progress.append((p.current, p.total))
        task = asyncio.ensure_future(record_progress())
        await native_wait_healthy(telemetry)
        await body(mission, action, telemetry, MissionItem, progress)
        task.cancel()
        return progress


def test_do_jump_repeats_the_leg_and_missionraw_progress_follows(shared_sitl):
    sitl, ep = start(shared_sitl)
    repeat = 2
    reached = Reached(ep.gcs_remote[1])

    async def body(mission, action, telemetry, MissionItem, progress):
        await mission.upload_mission(jump_mission(MissionItem, repeat))
        downloaded = await mission.download_mission()
        assert [(d.command, d.param1, d.param2) for d in downloaded][JUMP_SEQ] == (177, 1.0, float(repeat))
        await action.arm()
        await mission.start_mission()
        await native_wait_disarmed(telemetry, 90.0)             # landed at home, auto-disarmed
        assert await mission.is_mission_finished()              # mission_state COMPLETE

    progress = run(mission_raw_vehicle(ep, body), FLOW_TIMEOUT_S)
    assert reached.stop() == [0] + [1, 2] * (repeat + 1) + [4, 5]     # never the DO_JUMP (3)
    currents = [c for c, _ in progress]
    back_to_a = sum(1 for a, b in zip(currents, currents[1:]) if b == 1 and a > 1)
    assert back_to_a == repeat, currents                        # progress goes back to the target
    assert progress[-1] == (6, 6), progress
    north, east = rows_array(truth(sitl), "north", "east")
    assert visits(north, east, B_NE_M) == repeat + 1            # the leg flown repeat + 1 times
    assert visits(north, east, A_NE_M) == repeat + 1


def test_set_current_onto_a_do_jump_follows_it_without_counting_a_repetition(shared_sitl):
    sitl, ep = start(shared_sitl)

    async def body(mission, action, telemetry, MissionItem, progress):
        await mission.upload_mission(jump_mission(MissionItem, 1))
        await action.arm()
        await mission.start_mission()
        await eventually(lambda: asyncio.sleep(0, progress and progress[-1][0] == 2), 60.0,
                         "flying to B the first time", period_s=0.01)
        await mission.set_current_mission_item(JUMP_SEQ)        # onto the DO_JUMP, in flight
        await eventually(lambda: asyncio.sleep(0, progress[-1][0] == 1), 5.0, "back at its target A")
        await native_wait_disarmed(telemetry, 90.0)

    reached = Reached(ep.gcs_remote[1])
    run(mission_raw_vehicle(ep, body), FLOW_TIMEOUT_S)
    # A; the set-current onto the DO_JUMP goes back to A without counting; A, B; the jump's
    # one repetition: A, B; then home and land. (Counted, the jump would be used up: 0 1 1 2 4 5.)
    assert reached.stop() == [0, 1, 1, 2, 1, 2, 4, 5]
    north, east = rows_array(truth(sitl), "north", "east")
    assert visits(north, east, B_NE_M) == 2


# =========================================================================== speeds

LEG_N_M = 60.0
SPEED_ALT_M = 5.0
SPEED_WINDOW_M = (20.0, 45.0)
SPEED_TOL = 0.03             # of the asked speed
"""The speed flights use the Hummingbird: STARMAC's paper gains leave its velocity loop
underdamped (damping ratio 0.3, period 7 s, 50 m at 7 m/s), so over a short leg its mean
speed depends on where the window falls in the oscillation (tests/navigator/test_speed.py
checks both airframes over longer legs)."""


def start_hummingbird(shared_sitl):
    sitl = shared_sitl(speed="8", airframe="hummingbird")
    return sitl, sitl.endpoints


def mean_speed_over(rows, window=SPEED_WINDOW_M) -> float:
    north, vn, ve = rows_array(rows, "north", "vn", "ve")
    inside = (north > window[0]) & (north < window[1])
    assert inside.sum() > 50, "the leg was not flown"
    return float(np.hypot(vn, ve)[inside].mean())


def test_a_mission_item_at_5_m_s_is_flown_at_5_m_s(shared_sitl):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync, MissionItem, MissionPlan
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    sitl, ep = start_hummingbird(shared_sitl)

    async def flow():
        async with native_system(ep.api_url) as system:
            action, mission, telemetry = ActionAsync(system), MissionAsync(system), TelemetryAsync(system)
            assert await ParamAsync(system).get_param_float("MPC_XY_CRUISE") == pytest.approx(5.0)
            items = []
            for n in (0.0, LEG_N_M):
                it = MissionItem()
                it.latitude_deg, it.longitude_deg = offset_latlon(n, 0.0)
                it.relative_altitude_m, it.speed_m_s, it.is_fly_through = SPEED_ALT_M, 5.0, False
                items.append(it)
            await mission.set_return_to_launch_after_mission(False)
            await mission.upload_mission(MissionPlan(items))
            await native_wait_healthy(telemetry)
            await action.arm()
            await mission.start_mission()
            await eventually(mission.is_mission_finished, 90.0, "the mission")
            await asyncio.sleep(1.0)

    run(flow(), FLOW_TIMEOUT_S)
    assert mean_speed_over(truth(sitl)) == pytest.approx(5.0, rel=SPEED_TOL)


def test_do_change_speed_is_flown_grpc(shared_sitl):
    sitl, ep = start_hummingbird(shared_sitl)
    target = offset_latlon(LEG_N_M, 0.0)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            async for health in drone.telemetry.health():
                if health.is_global_position_ok and health.is_home_position_ok:
                    break
            await drone.action.arm()
            await drone.action.takeoff()
            await eventually(lambda: first(drone.telemetry.in_air()), 20.0, "in the air")
            await asyncio.sleep(2.0)
            await drone.action.set_current_speed(7.0)            # DO_CHANGE_SPEED
            await drone.action.goto_location(*target, HOME[2] + 2.5, 0.0)

            async def arrived():
                p = await first(drone.telemetry.position_velocity_ned())
                return p.position.north_m > LEG_N_M - 1.0 and abs(p.velocity.north_m_s) < 0.3
            await eventually(arrived, 60.0, "arrival")

    run(flow(), FLOW_TIMEOUT_S)
    assert mean_speed_over(truth(sitl)) == pytest.approx(7.0, rel=SPEED_TOL)


# =========================================================================== telemetry

LOCAL_TAKEOFF_M = 4.0


def test_local_frame_takeoff_then_the_telemetry_px4_scripts_request(shared_sitl):
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync, TelemetryError

    sitl, ep = start(shared_sitl)
    conn = listen(ep.gcs_remote[1], source_component=190)
    hover = (1.8263 * 9.81 / 4) / 9.8                            # STARMAC: m g / 4 / Tmax

    async def flow():
        async with native_system(ep.api_url) as system:
            telemetry = TelemetryAsync(system)
            await native_wait_healthy(telemetry)
            conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
            conn.mav.command_int_send(1, 1, M.MAV_FRAME_LOCAL_NED, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, 0, 0,
                                      math.nan, 0, 0, -LOCAL_TAKEOFF_M)        # z down: 4 m up
            ack = wait_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_NAV_TAKEOFF, 5, "ack")
            assert ack.result == M.MAV_RESULT_ACCEPTED
            await eventually(lambda: telemetry.in_air(), 20.0, "in the air")
            await telemetry.set_rate_imu(20.0)
            await telemetry.set_rate_scaled_imu(20.0)
            await telemetry.set_rate_actuator_output_status(10.0)

            async def hovering():
                p = await telemetry.position()
                return abs(p.relative_altitude_m - LOCAL_TAKEOFF_M) < 0.2
            await eventually(hovering, 40.0, "hovering at the local takeoff altitude")
            await asyncio.sleep(3.0)
            imu = await first(telemetry.subscribe_imu())
            scaled = await first(telemetry.subscribe_scaled_imu())
            outputs = await first(telemetry.subscribe_actuator_output_status())
            t0 = time.monotonic()
            with pytest.raises(TelemetryError) as refused:
                await telemetry.set_rate_raw_imu(10.0)           # not sent by this vehicle
            return imu, scaled, outputs, refused.value, time.monotonic() - t0

    imu, scaled, outputs, refused, refused_s = run(flow(), FLOW_TIMEOUT_S)
    for sample, tol in ((imu, 0.5), (scaled, 0.5)):              # hovering: the specific force is -g
        assert sample.acceleration_frd.down_m_s2 == pytest.approx(-9.81, abs=tol), sample
        assert math.hypot(sample.acceleration_frd.forward_m_s2, sample.acceleration_frd.right_m_s2) < tol
        w = sample.angular_velocity_frd
        assert math.hypot(w.forward_rad_s, w.right_rad_s, w.down_rad_s) < 0.1
    assert imu.magnetic_field_frd.forward_gauss == pytest.approx(scaled.magnetic_field_frd.forward_gauss, abs=0.05)
    assert outputs.active == 4 and len(outputs.actuator) >= 4
    assert np.mean(outputs.actuator[:4]) == pytest.approx(hover, abs=0.05), outputs.actuator[:4]
    assert refused.result.name == "UNSUPPORTED" and refused_s < ANSWER_S
    # REQUEST_MESSAGE over pymavlink: each once, at once
    for msgid, kind in ((M.MAVLINK_MSG_ID_HIGHRES_IMU, "HIGHRES_IMU"), (M.MAVLINK_MSG_ID_SCALED_IMU, "SCALED_IMU"),
                        (M.MAVLINK_MSG_ID_ACTUATOR_OUTPUT_STATUS, "ACTUATOR_OUTPUT_STATUS")):
        conn.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, msgid, 0, 0, 0, 0, 0, 0)
        wait_until(conn, kind, lambda m: True, 5, kind)
    rows = truth(sitl)
    assert -rows[-1]["down"] == pytest.approx(LOCAL_TAKEOFF_M, abs=0.25 + ESTIMATE_V_M), rows[-1]   # holding at -z
    assert max(-r["down"] for r in rows) < LOCAL_TAKEOFF_M + 1.5 + ESTIMATE_V_M     # STARMAC's overshoot
