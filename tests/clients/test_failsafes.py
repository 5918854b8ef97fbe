"""Failure injection and PX4's failsafes with real clients against the SITL.

* MAVSDK's Failure plugin, both generations (gRPC ``mavsdk_grpc``, native ``mavsdk.asyncio``):
  refused while SYS_FAILURE_EN is 0 (DENIED, PX4's answer; a MAVSDK that reads the parameter
  first says DISABLED), then a motor and a GPS failure accepted,
  an unmodelled one UNSUPPORTED, and the injected failures shown (FAILSAFE_STATUS,
  ``sectorpilot status``); MAVLINK_SIGNAL OFF silences the links and the datalink-loss
  failsafe brings the vehicle home.
* pymavlink drives a datalink loss (heartbeats, then none) and a low battery (SIM_* parameters),
  and sees arming refused while a condition holds.

Each failsafe ends in the mode PX4 would choose within the configured time, and landed and
disarmed where that is the action. The *world* tests show the simulator's side of the
HIL-link contract acting (its battery, its failures; docs/hil-link.md).
"""

from __future__ import annotations

import asyncio
import json
import math
import subprocess
import sys
import time

import pytest
from pymavlink import mavutil

from autopilot.mavlink.param_protocol import int32_to_float

from .common import ESTIMATE_SPREAD_H_M, Heartbeats, M, command, wait_until
from .mavsdk_support import eventually, first, grpc_drone, native_system, read_record, run

SPEED = "8"
FLOW_TIMEOUT_S = 120.0
LAND, HOLD, RETURN = 0x06040000, 0x03040000, 0x05040000


def gcs(port: int):
    """A pymavlink ground station on the vehicle's GCS link with the sectorpilot dialect
    (FAILSAFE_STATUS), after the vehicle's first heartbeat."""
    from autopilot.mavlink.dialect import use_dialect
    use_dialect()
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect="sectorpilot",
                                      source_system=255, source_component=190)
    wait_until(conn, "HEARTBEAT", lambda m: m.get_srcSystem() == 1 and m.get_srcComponent() == 1, 20,
               "the vehicle's heartbeat")
    conn.target_system, conn.target_component = 1, 1
    return conn


def start_with(start_sitl, speed: str = SPEED, record=None, **params):
    """A SITL, a pymavlink ground station on it, and ``params`` set: (sitl, endpoints, conn)."""
    sitl, ep = start_sitl(speed=speed, record=record)
    conn = gcs(ep.gcs_remote[1])
    for name, value in params.items():
        set_param(conn, name, value)
    return sitl, ep, conn


async def grpc_healthy(drone) -> None:
    async for health in drone.telemetry.health():
        if health.is_global_position_ok and health.is_home_position_ok:
            return


def set_param(conn, name: str, value) -> None:
    """PARAM_SET as PX4 expects it (INT32 byte-wise), waiting for the echo."""
    if isinstance(value, int):
        conn.mav.param_set_send(1, 1, name.encode(), int32_to_float(value), M.MAV_PARAM_TYPE_INT32)
    else:
        conn.mav.param_set_send(1, 1, name.encode(), float(value), M.MAV_PARAM_TYPE_REAL32)
    wait_until(conn, "PARAM_VALUE", lambda m: m.param_id == name, 10, f"the {name} echo")


def take_off(conn, alt_m: float = 3.0) -> None:
    assert command(conn, M.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, alt_m).result == 0
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "GLOBAL_POSITION_INT", lambda m: abs(m.relative_alt / 1000 - alt_m) < 0.2, 30, "takeoff")
    wait_until(conn, "HEARTBEAT", lambda m: m.custom_mode == HOLD, 20, "Hold after the takeoff")


def texts_until(conn, kind: str, condition, timeout_s: float, what: str):
    """Like wait_until, also collecting every STATUSTEXT meanwhile: (message, texts)."""
    m, texts, _ = timed_until(conn, kind, condition, timeout_s, what)
    return m, texts


def timed_until(conn, kind: str, condition, timeout_s: float, what: str):
    """(message, STATUSTEXTs meanwhile, the vehicle's time_boot_ms when it came): the stream is
    read in order, so the newest time_boot_ms before the message is its time."""
    texts, deadline, t_ms, chunks = [], time.monotonic() + timeout_s, None, {}
    while time.monotonic() < deadline:
        m = conn.recv_match(blocking=True, timeout=0.5)
        if m is None:
            continue
        t_ms = getattr(m, "time_boot_ms", t_ms)
        if m.get_type() == "STATUSTEXT":         # MAVLink 2 chunks (id, chunk_seq) joined
            if not m.id:
                texts.append(m.text)
                continue
            chunks.setdefault(m.id, []).append(m.text)
            if len(m.text) < 50:
                texts.append("".join(chunks.pop(m.id)))
        elif m.get_type() == kind and condition(m):
            return m, texts, t_ms
    raise AssertionError(f"{what}: not within {timeout_s} s (texts {texts})")


def now_ms(conn) -> int:
    """The vehicle's time now: the newest time_boot_ms after what was queued."""
    while conn.recv_match(blocking=False) is not None:
        pass
    return wait_until(conn, "ATTITUDE", lambda m: True, 5, "ATTITUDE").time_boot_ms


def wait_for_record(path, condition, timeout_s: float) -> list:
    """The simulator's true trajectory, re-read (flushed once a wall second) until
    ``condition(rows)``; a row being written is skipped."""
    deadline, rows = time.monotonic() + timeout_s, []
    while time.monotonic() < deadline:
        time.sleep(1.0)
        try:
            rows = read_record(path)
        except (ValueError, FileNotFoundError):
            continue
        if rows and condition(rows):
            return rows
    raise AssertionError(f"the true trajectory did not get there within {timeout_s} s (last {rows[-1:]})")


def landed_and_disarmed(conn, timeout_s: float) -> None:
    wait_until(conn, "HEARTBEAT", lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, timeout_s,
               "disarmed")
    wait_until(conn, "EXTENDED_SYS_STATE", lambda m: m.landed_state == M.MAV_LANDED_STATE_ON_GROUND, 10,
               "on the ground")


# =========================================================================== MAVSDK Failure plugin

def test_failure_plugin_grpc_is_refused_while_disabled_then_injects_a_motor_and_a_gps_failure(start_sitl):
    """MAVSDK's Failure plugin reads SYS_FAILURE_EN when it starts (this MAVSDK does not follow
    later changes), so the parameter is set between two sessions, as a PX4 user does."""
    from mavsdk_grpc.failure import FailureError, FailureResult, FailureType, FailureUnit
    sitl, ep, listener = start_with(start_sitl)

    async def refused():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_healthy(drone)
            with pytest.raises(FailureError) as error:
                await drone.failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, 1)
            # DISABLED when MAVSDK had read SYS_FAILURE_EN 0, else the vehicle's DENIED (PX4's)
            assert error.value._result.result in (FailureResult.Result.DENIED, FailureResult.Result.DISABLED)
            await drone.param.set_param_int("SYS_FAILURE_EN", 1)

    async def accepted():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_healthy(drone)
            await drone.failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, 1)
            await drone.failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
            with pytest.raises(FailureError) as unsupported:
                await drone.failure.inject(FailureUnit.SENSOR_AIRSPEED, FailureType.OFF, 0)
            assert unsupported.value._result.result is FailureResult.Result.UNSUPPORTED

    run(refused(), FLOW_TIMEOUT_S)
    run(accepted(), FLOW_TIMEOUT_S)
    status = wait_until(listener, "FAILSAFE_STATUS", lambda m: m.failure_count == 2, 10, "two failures shown")
    assert sorted(zip(status.failure_unit[:2], status.failure_type[:2], status.failure_instance[:2])) == [
        (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0), (M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 1)]
    shown = subprocess.run([sys.executable, "-m", "gcs_tools", "status", "--json", "--connect", ep.api_url],
                           capture_output=True, text=True, timeout=60)
    assert shown.returncode == 0, shown.stderr
    assert sorted(json.loads(shown.stdout)["failures"]) == ["gps off", "motor 1 off"]


def test_failure_plugin_native_is_refused_while_disabled_then_injects_a_motor_and_a_gps_failure(start_sitl):
    from mavsdk.asyncio.plugins.failure import FailureAsync, FailureError, FailureResult, FailureType, FailureUnit
    from mavsdk.asyncio.plugins.param import ParamAsync
    sitl, ep, listener = start_with(start_sitl)

    async def flow():
        async with native_system(ep.api_url) as system:
            failure, param = FailureAsync(system), ParamAsync(system)
            await asyncio.sleep(1.0)            # the plugin reads SYS_FAILURE_EN as it starts
            with pytest.raises(FailureError) as refused:
                await failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.OFF, 1)
            assert refused.value.result in (FailureResult.DENIED, FailureResult.DISABLED)
            await param.set_param_int("SYS_FAILURE_EN", 1)
            failure = FailureAsync(system)      # a plugin that starts now reads 1
            await asyncio.sleep(1.0)
            await failure.inject(FailureUnit.SYSTEM_MOTOR, FailureType.WRONG, 2)
            await failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0)
            with pytest.raises(FailureError) as unsupported:
                await failure.inject(FailureUnit.SYSTEM_SERVO, FailureType.OFF, 0)
            assert unsupported.value.result is FailureResult.UNSUPPORTED

    run(flow(), FLOW_TIMEOUT_S)
    status = wait_until(listener, "FAILSAFE_STATUS", lambda m: m.failure_count == 2, 10, "two failures shown")
    assert set(status.failure_unit[:2]) == {M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_UNIT_SENSOR_GPS}


def test_mavlink_signal_off_silences_the_vehicle_and_the_datalink_failsafe_brings_it_home(start_sitl, tmp_path):
    from mavsdk_grpc.failure import FailureType, FailureUnit
    record = tmp_path / "truth.csv"
    sitl, ep, listener = start_with(start_sitl, record=record, NAV_DLL_ACT=2, COM_DL_LOSS_T=5, SYS_FAILURE_EN=1)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_healthy(drone)
            await drone.action.arm()
            await drone.action.takeoff()
            await eventually(lambda: first_alt(drone), 30.0, "at the takeoff altitude")
            await drone.failure.inject(FailureUnit.SYSTEM_MAVLINK_SIGNAL, FailureType.OFF, 0)

    async def first_alt(drone):
        return (await first(drone.telemetry.position())).relative_altitude_m > 2.3

    run(flow(), FLOW_TIMEOUT_S)
    while listener.recv_match(blocking=False) is not None:
        pass                                        # what was sent before the silence
    assert listener.recv_match(type="HEARTBEAT", blocking=True, timeout=2.0) is None    # silent
    rows = wait_for_record(record, lambda rows: rows[-1]["landed"] == 1.0
                           and max(-r["down"] for r in rows) > 25.0, 90.0)
    sitl.stop()
    rows = read_record(record)
    assert max(-r["down"] for r in rows) > 25.0, "no RTL climb to RTL_RETURN_ALT"
    # home is where the estimate put the vehicle at arming: the truth lands off it by as much as
    # the receiver's error changed meanwhile
    assert rows[-1]["landed"] == 1.0 and math.hypot(rows[-1]["north"], rows[-1]["east"]) < 0.5 + ESTIMATE_SPREAD_H_M


# =========================================================================== pymavlink: datalink loss

def test_datalink_loss_lands_after_com_dl_loss_t_and_com_fail_act_t_and_disarms(start_sitl):
    sitl, ep, conn = start_with(start_sitl, "5")
    beats = Heartbeats(conn)
    set_param(conn, "NAV_DLL_ACT", 3)
    set_param(conn, "COM_DL_LOSS_T", 5)
    take_off(conn)
    beats.stop()
    stopped_ms = now_ms(conn)
    landing, texts, at_ms = timed_until(conn, "HEARTBEAT", lambda m: m.custom_mode == LAND, 30, "Land")
    assert (at_ms - stopped_ms) / 1000 == pytest.approx(5.0 + 5.0, abs=0.6)   # COM_DL_LOSS_T + COM_FAIL_ACT_T
    assert "GCS connection loss: switching to land in 5 seconds" in texts
    assert landing.system_status == M.MAV_STATE_CRITICAL
    landed_and_disarmed(conn, 60)
    status = wait_until(conn, "FAILSAFE_STATUS", lambda m: True, 5, "FAILSAFE_STATUS")
    assert status.conditions & 1                                           # still no GCS heartbeat


def test_arming_is_refused_while_the_gcs_is_lost_and_allowed_again_when_it_is_back(start_sitl):
    sitl, ep, conn = start_with(start_sitl, "5")
    beats = Heartbeats(conn)
    set_param(conn, "NAV_DLL_ACT", 1)
    set_param(conn, "COM_DL_LOSS_T", 5)
    beats.stop()
    wait_until(conn, "FAILSAFE_STATUS", lambda m: m.conditions & 1, 20, "the GCS lost")
    conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack, texts = texts_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM, 10, "ack")
    assert ack.result == M.MAV_RESULT_DENIED
    _, more = texts_until(conn, "HEARTBEAT", lambda m: True, 5, "a heartbeat")     # the reason follows
    assert "Preflight Fail: No connection to the ground control station" in texts + more
    beats = Heartbeats(conn)
    wait_until(conn, "FAILSAFE_STATUS", lambda m: not m.conditions & 1, 20, "the GCS back")
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    beats.stop()


# =========================================================================== world: the simulator's failures

def test_world_gps_failure_makes_the_vehicle_descend_and_land(start_sitl):
    """Needs the simulator to apply GPS OFF (ODOMETRY x, y, vx, vy NaN)."""
    sitl, ep, conn = start_with(start_sitl, "5", SYS_FAILURE_EN=1)
    take_off(conn, 4.0)
    ack = command(conn, M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    descending, texts = texts_until(conn, "HEARTBEAT", lambda m: m.custom_mode == LAND, 20, "Descend (AUTO.LAND)")
    status, more = texts_until(conn, "FAILSAFE_STATUS", lambda m: True, 5, "FAILSAFE_STATUS")
    assert status.action == 8 and status.conditions & 256                 # DESCEND, POSITION_INVALID
    _, landing = texts_until(conn, "HEARTBEAT", lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED,
                             60, "disarmed")
    assert "Failsafe activated: Autopilot disengaged, switching to descend" in texts + more + landing
    assert "Disarmed: landed" in landing
    landed_and_disarmed(conn, 10)


def test_world_motor_failure_takes_the_vehicle_down(start_sitl, tmp_path):
    """Needs the simulator to apply MOTOR OFF (that rotor gives no thrust)."""
    record = tmp_path / "truth.csv"
    sitl, ep, conn = start_with(start_sitl, "5", record, SYS_FAILURE_EN=1)
    take_off(conn, 5.0)
    ack = command(conn, M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 1)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    time.sleep(3.0)
    sitl.stop()
    rows = read_record(record)
    assert rows[-1]["landed"] == 1.0 or -rows[-1]["down"] < 1.0, "the vehicle flew on with a motor off"


def test_world_sitl_param_reaches_the_simulator_and_the_autopilots_table(start_sitl):
    """`sectorpilot sitl --param SIM_...` sets the simulator and the autopilot's table alike, so
    the push at the first sample keeps it: the pack drains to SIM_BAT_MIN_PCT 30 % in 10 s."""
    sitl, ep = start_sitl(speed=SPEED, sim_params=["SIM_BAT_DRAIN=10", "SIM_BAT_MIN_PCT=30"])
    conn = gcs(ep.gcs_remote[1])
    conn.mav.param_request_read_send(1, 1, b"SIM_BAT_DRAIN", -1)
    echo = wait_until(conn, "PARAM_VALUE", lambda m: m.param_id == "SIM_BAT_DRAIN", 10, "SIM_BAT_DRAIN")
    assert echo.param_value == 10.0
    take_off(conn)
    wait_until(conn, "BATTERY_STATUS", lambda m: m.battery_remaining <= 31, 30, "the pack at its floor")
    assert all(wait_until(conn, "BATTERY_STATUS", lambda m: True, 5, "BATTERY_STATUS").battery_remaining >= 29
               for _ in range(3))


def test_world_low_battery_lands_at_critical_and_refuses_to_arm(start_sitl):
    """Needs the simulated battery (BATTERY_STATUS from the simulator, SIM_BAT_*)."""
    sitl, ep, conn = start_with(start_sitl, "5", COM_LOW_BAT_ACT=2, SIM_BAT_DRAIN=40.0, SIM_BAT_MIN_PCT=4.0)
    take_off(conn)
    critical, texts = texts_until(conn, "BATTERY_STATUS",
                                  lambda m: m.charge_state >= M.MAV_BATTERY_CHARGE_STATE_CRITICAL, 60,
                                  "a critical battery")
    landing, more = texts_until(conn, "HEARTBEAT", lambda m: m.custom_mode == LAND, 30, "Land")
    assert any(t.startswith("Critical battery level") for t in texts + more)
    landed_and_disarmed(conn, 60)
    conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack, texts = texts_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM, 10,
                             "the arming answer")
    assert ack.result == M.MAV_RESULT_DENIED


def test_world_a_mission_with_a_draining_battery_returns_home_when_critical(start_sitl, tmp_path):
    """Needs the simulated battery: it drains to SIM_BAT_MIN_PCT 6 %, between BAT_EMERGEN_THR
    (5 %) and BAT_CRIT_THR (7 %): COM_LOW_BAT_ACT 3 returns home and lands there."""
    from mavsdk_grpc.mission import MissionItem, MissionPlan

    from .mavsdk_support import offset_latlon
    record = tmp_path / "truth.csv"
    sitl, ep, conn = start_with(start_sitl, SPEED, record, COM_LOW_BAT_ACT=3, SIM_BAT_DRAIN=40.0,
                                SIM_BAT_MIN_PCT=6.0)
    far = [offset_latlon(40.0 * k, 0.0) for k in range(1, 6)]

    def item(lat, lon):
        return MissionItem(lat, lon, 5.0, 5.0, True, float("nan"), float("nan"),
                           MissionItem.CameraAction.NONE, float("nan"), float("nan"), float("nan"),
                           float("nan"), float("nan"), MissionItem.VehicleAction.NONE)

    async def flow():
        async with grpc_drone(ep.api_url) as drone:
            await grpc_healthy(drone)
            await drone.mission.upload_mission(MissionPlan([item(*p) for p in far]))
            await drone.action.arm()
            await drone.mission.start_mission()

    run(flow(), FLOW_TIMEOUT_S)
    wait_until(conn, "HEARTBEAT", lambda m: m.custom_mode == RETURN, 90, "Return at a critical battery")
    landed_and_disarmed(conn, 120)
    sitl.stop()
    rows = read_record(record)
    assert max(r["north"] for r in rows) < 40.0 * 5 - 5.0, "the mission was flown to its end"
    assert math.hypot(rows[-1]["north"], rows[-1]["east"]) < 1.0, rows[-1]
