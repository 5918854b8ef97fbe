"""The estimator on the wire (issue 12 phase 2, issue 16's ground truth), with the real clients.

* Arming is refused before the estimate is aligned and aided (COMMAND_ACK DENIED and a
  "Preflight Fail" STATUSTEXT), and MAVSDK's health reports global/local position and home
  only once it is: held back deterministically by SIM_GPS_USED 3 (no fix), then released.
* The state source from the command line (``state_source=``) and from EST_SOURCE
  (in force disarmed, refused armed).
* GPS OFF in a hover: dead reckoning (ESTIMATOR_STATUS: aiding gone, position still
  valid), then the horizontal position invalid after EKF2_NOAID_TOUT and the commander's
  position-loss failsafe (Descend); gyro STUCK: attitude invalid.
* Ground truth with MAVSDK 4.x: ``set_rate_ground_truth`` accepted and ``ground_truth()``
  equal to the simulator's record within HIL_STATE_QUATERNION's quantisation.
"""

from __future__ import annotations

import asyncio
import math
import time

import pytest

from autopilot.mavlink.param_protocol import int32_to_float

from .common import M, command, wait_until
from .mavsdk_support import eventually, native_system, read_record, run
from .test_failsafes import gcs, set_param, take_off, texts_until

SPEED = "8"
FLOW_TIMEOUT_S = 120.0
ATTITUDE, POS_HORIZ_REL, PRED_POS_HORIZ_REL = 1, 8, 256
GPS_BIT, GYRO_BIT = M.MAV_SYS_STATUS_SENSOR_GPS, M.MAV_SYS_STATUS_SENSOR_3D_GYRO


def status_texts(conn, seconds: float) -> list[str]:
    texts, deadline = [], time.monotonic() + seconds
    while time.monotonic() < deadline:
        m = conn.recv_match(type="STATUSTEXT", blocking=True, timeout=0.2)
        if m is not None:
            texts.append(m.text)
    return texts


def test_arming_is_refused_until_the_estimate_is_aligned_and_health_follows_it(start_sitl):
    sitl, ep = start_sitl(speed=SPEED, sim_params=["SIM_GPS_USED=3"], wait_for_estimate=False)
    conn = gcs(ep.gcs_remote[1])
    wait_until(conn, "ESTIMATOR_STATUS", lambda m: m.flags & ATTITUDE, 30, "attitude aligned")
    sys_status = wait_until(conn, "SYS_STATUS", lambda m: True, 10, "SYS_STATUS")
    assert not sys_status.onboard_control_sensors_health & GPS_BIT
    assert not sys_status.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK
    conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack, texts = texts_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM,
                             10, "the arming's answer")
    texts += status_texts(conn, 1.0)
    assert ack.result == M.MAV_RESULT_DENIED
    assert "Preflight Fail: Estimator: GPS not fused: no 3D fix" in "".join(texts), texts   # chunked
    conn.mav.request_data_stream_send(1, 1, 0, 0, 0)
    conn.mav.command_long_send(1, 1, M.MAV_CMD_REQUEST_MESSAGE, 0, M.MAVLINK_MSG_ID_HOME_POSITION,
                               0, 0, 0, 0, 0, 0)
    assert conn.recv_match(type="HOME_POSITION", blocking=True, timeout=2.0) is None     # no home yet

    async def health_after_fix():
        async with native_system(ep.api_url) as system:
            from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
            telemetry = TelemetryAsync(system)
            health = await telemetry.health()
            assert not (health.is_global_position_ok or health.is_home_position_ok)
            set_param(conn, "SIM_GPS_USED", 10)           # the receiver gets its fix

            async def ready():
                h = await telemetry.health()
                return h.is_global_position_ok and h.is_local_position_ok and h.is_home_position_ok
            await eventually(ready, 60, "global, local position and home OK")
    run(health_after_fix(), FLOW_TIMEOUT_S)
    while conn.recv_match(blocking=False) is not None:      # what queued meanwhile
        pass
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED


@pytest.mark.parametrize("source", ["ground-truth", "estimator"])
def test_the_state_source_from_the_command_line(start_sitl, source):
    sitl, ep = start_sitl(speed=SPEED, state_source=source)
    conn = gcs(ep.gcs_remote[1])
    conn.mav.param_request_read_send(1, 1, b"EST_SOURCE", -1)
    echo = wait_until(conn, "PARAM_VALUE", lambda m: m.param_id == "EST_SOURCE", 10, "EST_SOURCE")
    assert round(echo.param_value) == (1 if source == "estimator" else 0) or \
        int32_from(echo.param_value) == (1 if source == "estimator" else 0)
    got = conn.recv_match(type="ESTIMATOR_STATUS", blocking=True, timeout=3.0)
    assert (got is not None) == (source == "estimator")
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED


def int32_from(value: float) -> int:
    import struct
    return struct.unpack("<i", struct.pack("<f", value))[0]


def test_the_state_source_from_the_parameter_disarmed_and_refused_armed(start_sitl):
    sitl, ep = start_sitl(speed=SPEED, state_source="ground-truth")
    conn = gcs(ep.gcs_remote[1])
    set_param(conn, "EST_SOURCE", 1)            # to the estimator: it aligns afresh
    wait_until(conn, "ESTIMATOR_STATUS", lambda m: True, 10, "the estimator reporting")
    conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack, texts = texts_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM,
                             10, "arming answered")
    assert ack.result == M.MAV_RESULT_DENIED, "armed on an estimate that is not aligned yet"
    wait_until(conn, "SYS_STATUS", lambda m: m.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK,
               60, "the estimate ready")
    assert command(conn, M.MAV_CMD_COMPONENT_ARM_DISARM, 1).result == M.MAV_RESULT_ACCEPTED
    conn.mav.param_set_send(1, 1, b"EST_SOURCE", int32_to_float(0), M.MAV_PARAM_TYPE_INT32)
    echo, texts = texts_until(conn, "PARAM_VALUE", lambda m: m.param_id == "EST_SOURCE", 10, "echo")
    texts += status_texts(conn, 1.0)
    assert int32_from(echo.param_value) == 1, "the state source changed while armed"
    assert "state source cannot change while armed" in "".join(texts), texts


def test_gps_off_in_a_hover_dead_reckons_then_the_position_is_invalid_and_it_descends(start_sitl):
    sitl, ep = start_sitl(speed=SPEED)
    conn = gcs(ep.gcs_remote[1])
    set_param(conn, "SYS_FAILURE_EN", 1)
    take_off(conn, 4.0)
    ack = command(conn, M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    reckoning, texts = texts_until(conn, "ESTIMATOR_STATUS",
                                   lambda m: not m.flags & PRED_POS_HORIZ_REL, 20, "aiding stopped")
    assert reckoning.flags & POS_HORIZ_REL, "dead reckoning: the position is still valid"
    invalid, more = texts_until(conn, "ESTIMATOR_STATUS", lambda m: not m.flags & POS_HORIZ_REL, 20,
                                "position invalid")
    # EKF2_NOAID_TOUT (5 s) after the last fix, no sooner
    assert (invalid.time_usec - reckoning.time_usec) * 1e-6 >= 3.0
    status, last = texts_until(conn, "FAILSAFE_STATUS", lambda m: m.action == 8, 20,
                               "the position-loss failsafe: Descend")
    assert status.conditions & 256                                      # POSITION_INVALID
    texts = "".join(texts + more + last + status_texts(conn, 1.0))
    assert "EKF: horizontal position invalid" in texts and "switching to descend" in texts, texts
    health = wait_until(conn, "SYS_STATUS", lambda m: True, 5, "SYS_STATUS")
    assert not health.onboard_control_sensors_health & GPS_BIT


def test_gyro_stuck_makes_the_attitude_invalid(start_sitl):
    sitl, ep = start_sitl(speed=SPEED)
    conn = gcs(ep.gcs_remote[1])
    set_param(conn, "SYS_FAILURE_EN", 1)
    wait_until(conn, "ESTIMATOR_STATUS", lambda m: m.flags & ATTITUDE, 10, "attitude valid")
    ack = command(conn, M.MAV_CMD_INJECT_FAILURE, M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_STUCK, 0)
    assert ack.result == M.MAV_RESULT_ACCEPTED
    wait_until(conn, "ESTIMATOR_STATUS", lambda m: not m.flags & ATTITUDE, 10, "attitude invalid")
    wait_until(conn, "SYS_STATUS", lambda m: not m.onboard_control_sensors_health & GYRO_BIT, 10,
               "gyro unhealthy")
    conn.mav.command_long_send(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack, texts = texts_until(conn, "COMMAND_ACK", lambda m: m.command == M.MAV_CMD_COMPONENT_ARM_DISARM,
                             10, "arming answered")
    assert ack.result == M.MAV_RESULT_DENIED
    texts += status_texts(conn, 1.0)
    assert "Preflight Fail: Estimator: IMU stuck" in "".join(texts), texts


def test_ground_truth_with_mavsdk_equals_the_simulators_record(start_sitl, tmp_path):
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync

    record = tmp_path / "truth.csv"
    sitl, ep = start_sitl(speed="4", record=record)
    samples = []

    async def flow():
        async with native_system(ep.api_url) as system:
            telemetry, action = TelemetryAsync(system), ActionAsync(system)
            await telemetry.set_rate_ground_truth(20.0)        # answered ACCEPTED (else it raises)
            await action.set_takeoff_altitude(5.0)
            await action.arm()
            await action.takeoff()
            await asyncio.sleep(4.0)
            async for gt in telemetry.subscribe_ground_truth():
                samples.append((time.monotonic(), gt.latitude_deg, gt.longitude_deg, gt.absolute_altitude_m))
                if len(samples) >= 60:
                    break
    run(flow(), FLOW_TIMEOUT_S)
    sitl.stop()
    rows = read_record(record)
    from mavkit.geo import PX4_SITL_HOME, geodetic_to_ned
    track = [(r["north"], r["east"], r["down"]) for r in rows]
    for _, lat, lon, alt in samples:
        point = geodetic_to_ned(lat, lon, alt, PX4_SITL_HOME)
        nearest = min(math.dist(point, p) for p in track)
        assert nearest < 0.02, f"ground truth {point} is {nearest:.3f} m from the simulator's record"
    heights = [-geodetic_to_ned(lat, lon, alt, PX4_SITL_HOME)[2] for _, lat, lon, alt in samples]
    assert max(heights) > 2.0, "the samples were taken in flight"


def test_the_tlog_records_the_truth_and_the_estimate_at_10_hz_unasked(start_sitl, tmp_path):
    from pymavlink import mavutil

    record = tmp_path / "truth.csv"
    sitl, ep = start_sitl(speed=SPEED, log_dir=tmp_path, record=record)
    conn = gcs(ep.gcs_remote[1])
    start = wait_until(conn, "ATTITUDE", lambda m: True, 10, "ATTITUDE").time_boot_ms
    wait_until(conn, "ATTITUDE", lambda m: m.time_boot_ms > start + 5000, 30, "5 s more")
    conn.close()
    sitl.stop()
    log = mavutil.mavlink_connection(str(ep.tlog), dialect="common")
    truth, estimate = [], []
    while (m := log.recv_match(type=["HIL_STATE_QUATERNION", "ODOMETRY"])) is not None:
        (truth if m.get_type() == "HIL_STATE_QUATERNION" else estimate).append(m)
    t_truth = [m.time_usec for m in truth]
    assert len(truth) > 50 and all(b - a == 100_000 for a, b in zip(t_truth, t_truth[1:]))
    assert len(estimate) > 50 and all(m.estimator_type == M.MAV_ESTIMATOR_TYPE_AUTOPILOT for m in estimate)
    rows = {round(r["t"] * 1e6): r for r in read_record(record)}
    from mavkit.geo import PX4_SITL_HOME, geodetic_to_ned
    for m in truth[-20:]:                         # the simulator's truth of that step
        r = rows[m.time_usec]
        point = geodetic_to_ned(m.lat * 1e-7, m.lon * 1e-7, m.alt * 1e-3, PX4_SITL_HOME)
        assert math.dist(point, (r["north"], r["east"], r["down"])) < 0.02
    assert all(math.dist((m.x, m.y, m.z), (0.0, 0.0, 0.0)) < 5.0 for m in estimate[-20:])
