"""The two processes over MAVLink in lockstep: flight, dialect, agreement, logs."""

from __future__ import annotations

import csv
import os
import time

import numpy as np
import pytest
from pymavlink import mavutil

from airframes import load_airframe
from autopilot.flights import load_flight
from autopilot.mavlink.dialect import mavlink as dialect
from autopilot.mavlink.dialect import use_dialect
from verification.run import run_verification

from .conftest import free_udp_port, recv

POSITION_YAW = 0b100111111000          # type_mask: x, y, z and yaw used
CLIENT_SPEED = "20"
"""Flights with a Python client: faster than real time, but slow enough that pymavlink keeps
up with the telemetry (its rates are in simulation time) and offboard setpoints stay fresh."""


@pytest.fixture
def restore_mavlink_env():
    saved = os.environ.get("MAVLINK20")
    yield
    if saved is None:
        os.environ.pop("MAVLINK20", None)
    else:
        os.environ["MAVLINK20"] = saved
    mavutil.set_dialect("common")


def connect(port: int, dialect: str = "common"):
    conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", dialect=dialect, source_system=255)
    recv(conn, "HEARTBEAT", condition=lambda m: m.get_srcComponent() == 1)
    conn.target_system, conn.target_component = 1, 1
    return conn


def arm(conn) -> None:
    conn.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
    ack = recv(conn, "COMMAND_ACK", condition=lambda m: m.command == mavutil.mavlink.MAV_CMD_COMPONENT_ARM_DISARM)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED


def goto(conn, north: float, east: float, down: float, yaw: float = 0.0) -> None:
    conn.mav.set_position_target_local_ned_send(0, 1, 1, mavutil.mavlink.MAV_FRAME_LOCAL_NED, POSITION_YAW,
                                                north, east, down, 0, 0, 0, 0, 0, 0, yaw, 0)


def offboard(conn) -> None:
    """Enter OFFBOARD (PX4 main mode 6) once a setpoint is flowing, as MAVSDK does."""
    goto(conn, 0.0, 0.0, 0.0)
    conn.mav.command_long_send(1, 1, mavutil.mavlink.MAV_CMD_DO_SET_MODE, 0, 1, 6, 0, 0, 0, 0, 0)
    ack = recv(conn, "COMMAND_ACK", condition=lambda m: m.command == mavutil.mavlink.MAV_CMD_DO_SET_MODE)
    assert ack.result == mavutil.mavlink.MAV_RESULT_ACCEPTED


def fly_to(conn, target, timeout_s=60.0, tolerance_m=0.05):
    """Stream offboard position setpoints until the vehicle holds ``target``."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        goto(conn, *target)
        pos = recv(conn, "LOCAL_POSITION_NED")
        if np.linalg.norm(np.array([pos.x, pos.y, pos.z]) - target) < tolerance_m and abs(pos.vx) < 0.05:
            return pos
    raise AssertionError(f"never reached {target}")


def test_hover_and_step_in_lockstep_with_sector_status_for_every_loop(start_sitl, restore_mavlink_env):
    extra = free_udp_port()
    _, ep = start_sitl(airframe="hummingbird", gcs=[f"127.0.0.1:{extra}"], speed=CLIENT_SPEED)
    stock = connect(ep.gcs_remote[1], dialect="common")
    use_dialect(make_current=False)
    custom = connect(extra, dialect="sectorpilot")
    arm(stock)
    offboard(stock)
    fly_to(stock, np.array([0.0, 0.0, -1.0]))           # take off and hover
    fly_to(stock, np.array([1.0, 0.0, -1.0]))           # a 1 m step
    # the dialect client decodes SECTOR_STABILITY_STATUS by name, one per loop (the newest)
    seen = {}
    deadline = time.monotonic() + 3.0
    while time.monotonic() < deadline:
        goto(stock, 1.0, 0.0, -1.0)                     # keep offboard alive (its loss returns home)
        m = custom.recv_match(type="SECTOR_STABILITY_STATUS", blocking=True, timeout=0.5)
        if m is not None:
            seen[m.loop] = m
    assert set(seen) == {0, 1, 2, 3}
    assert seen[3].k == pytest.approx(5 / 3, rel=1e-6) and seen[3].status in (1, 2)
    assert seen[3].input_energy > 0 and np.isfinite(seen[3].a)
    # a stock client gets the NAMED_VALUE_FLOAT mirror instead
    names = set()
    deadline = time.monotonic() + 20
    while len(names) < 12 and time.monotonic() < deadline:
        m = stock.recv_match(type="NAMED_VALUE_FLOAT", blocking=True, timeout=0.5)
        if m is not None:
            names.add(m.name)
    assert names == {f"SEC_{q}_{loop}" for q in "AMS" for loop in ("YW", "ETA", "VI", "ZETA")}


def test_sector_status_is_streamed_on_the_ground_as_idle(start_sitl, restore_mavlink_env):
    """A ground station that connects before take-off sees the dialect (status IDLE) and its
    mirror; arming makes the loops run."""
    extra = free_udp_port()
    _, ep = start_sitl(airframe="hummingbird", gcs=[f"127.0.0.1:{extra}"], speed=CLIENT_SPEED)
    stock = connect(ep.gcs_remote[1], dialect="common")
    use_dialect(make_current=False)
    custom = connect(extra, dialect="sectorpilot")
    seen = {}
    deadline = time.monotonic() + 20
    while len(seen) < 4 and time.monotonic() < deadline:
        m = custom.recv_match(type="SECTOR_STABILITY_STATUS", blocking=True, timeout=0.5)
        if m is not None:
            seen[m.loop] = m
    idle = dialect.SECTOR_STATUS_IDLE
    assert {loop: m.status for loop, m in seen.items()} == {loop: idle for loop in range(4)}
    mirror = recv(stock, "NAMED_VALUE_FLOAT", condition=lambda m: m.name == "SEC_S_ZETA")
    assert mirror.value == 3.0
    arm(stock)
    running = recv(custom, "SECTOR_STABILITY_STATUS", condition=lambda m: m.loop == 0 and m.status != idle)
    assert running.status in (0, 1, 2)


def read_record(path, until_s):
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline:
        if path.exists():
            with open(path) as f:
                rows = list(csv.DictReader(f))
            if rows and float(rows[-1]["t"]) >= until_s:
                return rows
        time.sleep(0.2)
    raise AssertionError(f"{path} never reached t = {until_s}")


FLIGHT_CSV = "t,north,east,down,yaw\n0,0,0,-1,0\n1,1,0,-1,0\n4,1,-1,-1.5,45\n8,0,0,-1,-30\n12,0,0,-1,-30\n"


def two_process_trajectory(start_sitl, tmp_path, name, **options):
    flight = tmp_path / "flight.csv"
    flight.write_text(FLIGHT_CSV)
    record = tmp_path / f"{name}.csv"
    sitl, _ = start_sitl(airframe="hummingbird", flight=str(flight), record=record, **options)
    rows = read_record(record, 12.0)
    sitl.stop()
    return np.array([[float(r[c]) for c in ("t", "north", "east", "down", "yaw")] for r in rows])


def test_two_process_flight_agrees_with_the_in_process_verify_flight(start_sitl, tmp_path):
    sitl_run = two_process_trajectory(start_sitl, tmp_path, "a")
    flight = load_flight(str(tmp_path / "flight.csv"))
    result = run_verification(load_airframe("hummingbird"), flight)
    verify = np.column_stack([result.trace.t_s, np.array(result.trace.zeta_ned_m)])
    n = min(len(verify), int(np.searchsorted(sitl_run[:, 0], 12.0 - 1e-9)))
    np.testing.assert_allclose(sitl_run[:n, 0], verify[:n, 0], atol=1e-9)
    diff = np.abs(sitl_run[:n, 1:4] - verify[:n, 1:4]).max()
    assert np.abs(verify[:n, 1:4]).max() > 0.9             # it did fly the steps
    assert diff < 1e-4, diff                                # ODOMETRY is float32: ~1e-7 m per sample


def test_two_lockstep_runs_with_the_same_seed_give_the_same_trajectory(start_sitl, tmp_path):
    a = two_process_trajectory(start_sitl, tmp_path, "a", effects="wind,drag,noise", seed=3)
    b = two_process_trajectory(start_sitl, tmp_path, "b", effects="wind,drag,noise", seed=3)
    n = min(len(a), len(b))
    assert n > 1000 and np.array_equal(a[:n], b[:n])


def test_tlog_opens_with_pymavlink_and_holds_heartbeats_and_sector_status(start_sitl, tmp_path, restore_mavlink_env):
    # ground truth: offboard setpoints 1 m above the origin, a height the estimate cannot
    # tell from the ground to within its vertical error
    sitl, ep = start_sitl(airframe="starmac", log_dir=tmp_path / "logs", speed=CLIENT_SPEED,
                          state_source="ground-truth")
    conn = connect(ep.gcs_remote[1])
    arm(conn)
    offboard(conn)
    fly_to(conn, np.array([0.0, 0.0, -1.0]))
    fly_to(conn, np.array([0.5, 0.5, -1.0]))
    sitl.stop()
    use_dialect(make_current=False)
    log = mavutil.mavlink_connection(str(ep.tlog), dialect="sectorpilot")
    counts = {}
    while (m := log.recv_match()) is not None:
        counts[m.get_type()] = counts.get(m.get_type(), 0) + 1
    assert counts.get("HEARTBEAT", 0) >= 2
    assert counts.get("SECTOR_STABILITY_STATUS", 0) >= 4
    assert counts.get("COMMAND_LONG", 0) >= 1 and counts.get("COMMAND_ACK", 0) >= 1   # both directions
