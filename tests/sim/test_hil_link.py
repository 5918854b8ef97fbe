"""``python -m sim`` end to end: the HIL link in lockstep against a tiny autopilot peer.

The peer is plain pymavlink on a UDP socket. Every sim process binds an
ephemeral port on 127.0.0.1 and is killed at teardown, even on failure. The
processes run with ``SECTORPILOT_NO_NUMBA=1``: the link does not depend on how
the physics kernel runs, and the plain-Python kernel starts in a fraction of
the time of loading numba's cache.
"""

from __future__ import annotations

import csv
import math
import os
import select
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mavlink

from airframes import G_M_S2, load_airframe
from mavkit.geo import EARTH_RADIUS_M
from sim.pacing import MAX_LAG_S, Pacer

from ..processes import cpu_s

REPO = Path(__file__).resolve().parents[2]
HUMMINGBIRD = load_airframe("hummingbird")
TS_US = round(HUMMINGBIRD.control.Ts_s * 1e6)
HOVER = HUMMINGBIRD.physical.m_kg * G_M_S2 / (4 * HUMMINGBIRD.physical.Tmax_N)
HOVERING_AT_1M = ("--start-hovering", "--start-ned", "0,0,-1")


class Peer:
    """The autopilot's end: sends HEARTBEAT / HIL_ACTUATOR_CONTROLS, parses the sim's datagrams."""

    def __init__(self, sim_port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sim = ("127.0.0.1", sim_port)
        self.mav = mavlink.MAVLink(None, 1, mavlink.MAV_COMP_ID_AUTOPILOT1)
        self.last_answer = None

    def close(self) -> None:
        self.sock.close()

    def send_raw(self, data: bytes) -> None:
        self.sock.sendto(data, self.sim)

    def heartbeat(self) -> None:
        self.send_raw(self.mav.heartbeat_encode(
            mavlink.MAV_TYPE_QUADROTOR, mavlink.MAV_AUTOPILOT_GENERIC, 129, 0,
            mavlink.MAV_STATE_ACTIVE).pack(self.mav))

    def answer(self, time_usec: int, controls) -> None:
        controls = list(controls) + [0.0] * (16 - len(controls))
        self.send_raw(self.mav.hil_actuator_controls_encode(time_usec, controls, 129, 1)
                      .pack(self.mav))
        self.last_answer = (time_usec, controls)

    def receive(self, timeout_s: float = 5.0) -> dict:
        """The next datagram's messages by type (a fresh parser per datagram)."""
        self.sock.settimeout(timeout_s)
        data, _ = self.sock.recvfrom(65535)
        parser = mavlink.MAVLink(None)
        messages = parser.parse_buffer(data) or []
        return {m.get_type(): m for m in messages}

    def fly(self, n_steps: int, controls) -> dict:
        """Answer ``n_steps`` new steps with ``controls`` (re-answering duplicates as the
        autopilot does); return the datagram of the step after them."""
        answered = 0
        while True:
            msgs = self.receive()
            t = msgs["HIL_SENSOR"].time_usec
            if self.last_answer and t == self.last_answer[0]:
                self.answer(*self.last_answer)
                continue
            if answered == n_steps:
                return msgs
            self.answer(t, controls)
            answered += 1


class SimProcess:
    """A running ``python -m sim``; ``port`` from its first stdout line."""

    def __init__(self, *args: str):
        env = dict(os.environ, SECTORPILOT_NO_NUMBA="1", PYTHONPATH=str(REPO))
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "sim", "--hil-port", "0", *args], cwd=REPO, env=env,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        ready, _, _ = select.select([self.proc.stdout], [], [], 30.0)
        line = self.proc.stdout.readline() if ready else ""
        assert line.startswith("sim: listening on udp "), (line, self.stop())
        self.port = int(line.rsplit(":", 1)[1])

    def stop(self, sig=signal.SIGTERM):
        """Signal the process; ``(returncode, stderr)``."""
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
        try:
            _, err = self.proc.communicate(timeout=10)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            _, err = self.proc.communicate()
        return self.proc.returncode, err


@pytest.fixture
def launch():
    """``launch(*args) -> (sim, peer)``; everything started is stopped at teardown."""
    started = []

    def _launch(*args):
        sensors = () if "--sensors" in args else ("--sensors", "measured")
        sim = SimProcess("--airframe", "hummingbird", "--speed", "max", *sensors, *args)
        peer = Peer(sim.port)
        started.append((sim, peer))
        return sim, peer

    yield _launch
    for sim, peer in started:
        peer.close()
        if sim.proc.poll() is None:
            sim.proc.kill()
        sim.proc.communicate()


def test_silent_until_the_autopilot_speaks_then_sends_t0(launch):
    sim, peer = launch(*HOVERING_AT_1M)
    with pytest.raises(socket.timeout):
        peer.receive(timeout_s=0.3)
    peer.heartbeat()
    msgs = peer.receive()
    assert set(msgs) == {"HIL_SENSOR", "ODOMETRY", "HIL_GPS", "HIL_STATE_QUATERNION", "BATTERY_STATUS"}
    sensor, odom, gps = msgs["HIL_SENSOR"], msgs["ODOMETRY"], msgs["HIL_GPS"]
    assert sensor.time_usec == odom.time_usec == gps.time_usec == 0
    assert sensor.get_srcSystem() == 1
    assert sensor.get_srcComponent() == mavlink.MAV_COMP_ID_SYSTEM_CONTROL
    assert sensor.zacc == pytest.approx(-G_M_S2, abs=1e-5) and sensor.fields_updated == 7167
    assert (odom.frame_id, odom.child_frame_id) == (mavlink.MAV_FRAME_LOCAL_NED,) * 2
    assert (odom.x, odom.y, odom.z) == (0.0, 0.0, -1.0)
    assert odom.q == [1.0, 0.0, 0.0, 0.0] and math.isnan(odom.pose_covariance[0])
    assert gps.fix_type == 3 and gps.alt == 489000
    rc, err = sim.stop()
    assert rc == 0 and "autopilot connected from udp 127.0.0.1:" in err


def test_lockstep_resends_ignores_stale_answers_and_advances_by_ts(launch):
    sim, peer = launch(*HOVERING_AT_1M)
    peer.heartbeat()
    assert peer.receive()["HIL_SENSOR"].time_usec == 0
    start = time.monotonic()
    assert peer.receive()["HIL_SENSOR"].time_usec == 0          # no answer: re-sent
    assert time.monotonic() - start > 0.05
    peer.answer(123, [HOVER] * 4)                               # stale: ignored
    assert peer.receive()["HIL_SENSOR"].time_usec == 0
    peer.answer(0, [HOVER] * 4)
    msgs = peer.fly(0, [HOVER] * 4)                             # the next new step
    assert msgs["HIL_SENSOR"].time_usec == msgs["ODOMETRY"].time_usec == TS_US
    assert "HIL_GPS" not in msgs
    msgs = peer.fly(19, [HOVER] * 4)
    assert msgs["HIL_SENSOR"].time_usec == 200_000 and "HIL_GPS" in msgs


@pytest.mark.parametrize("wait", [(), ("--busy-poll-us", "1000")], ids=["blocking", "busy-poll"])
def test_a_silent_autopilot_gets_slow_resends_without_spinning(launch, wait):
    sim, peer = launch(*wait)
    peer.heartbeat()
    peer.receive()
    before_s, start, times = cpu_s(sim.proc.pid), time.monotonic(), []
    while time.monotonic() - start < 0.6:
        try:
            times.append(peer.receive(timeout_s=0.2)["HIL_SENSOR"].time_usec)
        except socket.timeout:
            pass
    assert times == [0] * len(times) and 3 <= len(times) <= 7
    assert cpu_s(sim.proc.pid) - before_s < 0.1
    peer.answer(0, [0.0] * 4)
    assert peer.fly(0, [0.0] * 4)["HIL_SENSOR"].time_usec == TS_US


@pytest.mark.parametrize("wait", [(), ("--busy-poll-us", "1000")], ids=["blocking", "busy-poll"])
def test_hover_thrust_holds_the_hover(launch, wait):
    sim, peer = launch(*HOVERING_AT_1M, *wait)
    peer.heartbeat()
    odom = peer.fly(300, [HOVER] * 4)["ODOMETRY"]
    assert odom.time_usec == 300 * TS_US
    assert odom.z == pytest.approx(-1.0, abs=1e-3)
    assert max(abs(v) for v in (odom.vx, odom.vy, odom.vz)) < 1e-3


def test_zero_thrust_falls(launch):
    sim, peer = launch(*HOVERING_AT_1M)
    peer.heartbeat()
    z = [peer.fly(10, [0.0] * 4)["ODOMETRY"].z for _ in range(3)]
    assert -1.0 < z[0] < z[1] < z[2]


def test_hil_state_quaternion_reports_home_plus_ned(launch):
    sim, peer = launch("--state-message", "hil_state_quaternion", "--start-hovering",
                       "--start-ned", "10,-20,-5", "--home", "47.0,8.0,400")
    peer.heartbeat()
    msgs = peer.receive()
    assert set(msgs) == {"HIL_SENSOR", "HIL_STATE_QUATERNION", "HIL_GPS", "BATTERY_STATUS"}
    hsq, gps = msgs["HIL_STATE_QUATERNION"], msgs["HIL_GPS"]
    lat = round((47.0 + math.degrees(10.0 / EARTH_RADIUS_M)) * 1e7)
    lon = round((8.0 + math.degrees(-20.0 / (EARTH_RADIUS_M * math.cos(math.radians(47.0)))))
                * 1e7)
    assert (hsq.lat, hsq.lon, hsq.alt) == (gps.lat, gps.lon, gps.alt) == (lat, lon, 405000)
    assert hsq.attitude_quaternion == [1.0, 0.0, 0.0, 0.0]
    assert hsq.zacc == round(-G_M_S2 / 9.80665 * 1000)
    peer.answer(0, [0.0] * 4)
    assert peer.fly(30, [0.0] * 4)["HIL_STATE_QUATERNION"].vz > 0


def test_record_has_one_true_state_row_per_step(launch, tmp_path):
    path = tmp_path / "flight.csv"
    sim, peer = launch(*HOVERING_AT_1M, "--record", str(path))
    peer.heartbeat()
    peer.fly(50, [HOVER] * 4)
    rc, err = sim.stop()
    assert rc == 0 and "Traceback" not in err
    with path.open() as f:
        rows = list(csv.reader(f))
    assert rows[0] == "t,north,east,down,vn,ve,vd,roll,pitch,yaw,p,q,r,landed".split(",")
    assert len(rows) == 51
    assert [float(r[0]) for r in rows[1:]] == [k / 100 for k in range(1, 51)]
    assert all(float(r[3]) == pytest.approx(-1.0, abs=1e-5) and r[13] == "0" for r in rows[1:])


def test_record_is_flushed_while_the_autopilot_is_silent(launch, tmp_path):
    path = tmp_path / "flight.csv"
    sim, peer = launch("--record", str(path))
    peer.heartbeat()
    peer.fly(10, [0.0] * 4)
    time.sleep(0.3)
    assert len(path.read_text().splitlines()) == 11
    assert sim.proc.poll() is None


def test_a_restarted_autopilot_on_a_new_port_takes_over(launch):
    sim, first = launch(*HOVERING_AT_1M)
    first.heartbeat()
    first.fly(10, [HOVER] * 4)
    first.close()
    second = Peer(sim.port)
    try:
        second.heartbeat()
        assert second.receive()["HIL_SENSOR"].time_usec == 10 * TS_US
        second.answer(10 * TS_US, [HOVER] * 4)
        assert second.fly(5, [HOVER] * 4)["HIL_SENSOR"].time_usec == 16 * TS_US
    finally:
        second.close()
    rc, err = sim.stop()
    assert rc == 0 and "(restart)" in err


def test_garbage_and_nan_controls_do_not_crash_it(launch):
    sim, peer = launch(*HOVERING_AT_1M)
    peer.heartbeat()
    assert peer.receive()["HIL_SENSOR"].time_usec == 0
    good = peer.mav.hil_actuator_controls_encode(0, [HOVER] * 16, 129, 1).pack(peer.mav)
    stranger = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    try:
        for junk in (b"", b"\xfd", b"hello", bytes(range(256)), good[:-1] + b"\0",
                     good[:20], b"\xfd\xff" + bytes(300)):
            peer.send_raw(junk)
            stranger.sendto(junk, ("127.0.0.1", sim.port))
    finally:
        stranger.close()
    peer.answer(0, [math.nan, math.inf, -1.0, 2.0])
    msgs = peer.fly(3, [math.nan] * 4)
    assert msgs["HIL_SENSOR"].time_usec == 4 * TS_US
    rc, err = sim.stop()
    assert rc == 0 and err.count("clamped controls") == 1 and "Traceback" not in err


@pytest.mark.parametrize("sig, connected", [(signal.SIGTERM, True), (signal.SIGINT, True),
                                             (signal.SIGTERM, False)])
def test_signals_exit_0_without_traceback(launch, sig, connected):
    sim, peer = launch()
    if connected:
        peer.heartbeat()
        peer.fly(5, [0.0] * 4)
    rc, err = sim.stop(sig)
    assert rc == 0 and "Traceback" not in err


def test_speed_factor_paces_sim_time(launch):
    sim, peer = launch(*HOVERING_AT_1M, "--speed", "2")
    peer.heartbeat()
    peer.receive()
    start = time.monotonic()
    peer.answer(0, [HOVER] * 4)
    peer.fly(49, [HOVER] * 4)                           # 0.5 s of sim time
    assert time.monotonic() - start >= 0.25 - 0.02


@pytest.mark.parametrize("args", [
    ("--airframe", "nosuch"),
    ("--airframe", "starmac", "--effects", "flapping,bogus"),
    ("--airframe", "starmac", "--start-ned", "1,2"),
    ("--airframe", "starmac", "--start-ned", "a,b,c"),
    ("--airframe", "starmac", "--speed", "-3"),
    ("--airframe", "starmac", "--state-message", "hil_state"),
    ("--airframe", "starmac", "--busy-poll-us", "-1"),
    ("--effects", "none"),
    ("--airframe", "starmac", "--fail", "motor:9:off"),
    ("--airframe", "starmac", "--fail", "gps:0:off@soon"),
    ("--airframe", "starmac", "--param", "SIM_BAT_DRAIN=0"),
    ("--airframe", "starmac", "--param", "SIM_NOPE=1"),
])
def test_bad_arguments_exit_2_with_one_line(args):
    env = dict(os.environ, SECTORPILOT_NO_NUMBA="1", PYTHONPATH=str(REPO))
    done = subprocess.run([sys.executable, "-m", "sim", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=30)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.startswith("sim: error: ") and done.stderr.count("\n") == 1


def test_fail_motor_1_off_at_half_a_second_drops_the_front(launch):
    sim, peer = launch(*HOVERING_AT_1M, "--fail", "motor:1:off@0.5")
    peer.heartbeat()
    at_fail = peer.fly(50, [HOVER] * 4)["ODOMETRY"]
    assert at_fail.time_usec == 500_000 and at_fail.z == pytest.approx(-1.0, abs=1e-6)
    assert at_fail.q == pytest.approx([1.0, 0.0, 0.0, 0.0], abs=1e-9)
    peer.answer(at_fail.time_usec, [HOVER] * 4)
    later = peer.fly(29, [HOVER] * 4)["ODOMETRY"]
    assert later.time_usec == 800_000
    assert later.z > -0.95 and later.vz > 0.3 and later.q[2] < -0.05    # sinking, nose down
    rc, err = sim.stop()
    assert rc == 0 and "sim: failure motor:1:off@0.5" in err and "Traceback" not in err


def test_failure_commands_and_sim_params_over_the_link(launch):
    """MAV_CMD_INJECT_FAILURE (GPS off) and a PARAM_SET in the datagram of step 0's answer:
    applied from step 1, answered in step 1's datagram."""
    sim, peer = launch(*HOVERING_AT_1M, "--param", "SIM_GPS_USED=3")
    peer.heartbeat()
    first = peer.receive()
    assert first["HIL_GPS"].fix_type == 0 and first["HIL_GPS"].satellites_visible == 3
    assert first["BATTERY_STATUS"].battery_remaining == 100
    mav = peer.mav
    commands = (mav.command_long_encode(0, 0, mavlink.MAV_CMD_INJECT_FAILURE, 0,
                                        mavlink.FAILURE_UNIT_SENSOR_GPS, mavlink.FAILURE_TYPE_OFF,
                                        0, 0, 0, 0, 0).pack(mav)
                + mav.param_set_encode(0, 0, b"SIM_BAT_DRAIN", 20.0,
                                       mavlink.MAV_PARAM_TYPE_REAL32).pack(mav))
    answer = mav.hil_actuator_controls_encode(0, [HOVER] * 4 + [0.0] * 12, 129, 1).pack(mav)
    peer.send_raw(commands + answer)
    peer.last_answer = (0, [HOVER] * 4)
    second = peer.fly(0, [HOVER] * 4)
    ack, value = second["COMMAND_ACK"], second["PARAM_VALUE"]
    assert (ack.command, ack.result) == (mavlink.MAV_CMD_INJECT_FAILURE, mavlink.MAV_RESULT_ACCEPTED)
    assert ack.get_srcSystem() == 1 and ack.get_srcComponent() == mavlink.MAV_COMP_ID_SYSTEM_CONTROL
    assert (value.param_id, value.param_value) == ("SIM_BAT_DRAIN", 20.0)
    assert math.isnan(second["ODOMETRY"].x) and math.isfinite(second["ODOMETRY"].z)
    peer.answer(TS_US, [HOVER] * 4)
    msgs = peer.fly(18, [HOVER] * 4)                     # t = 0.2 s: no fix sent
    assert msgs["HIL_SENSOR"].time_usec == 200_000 and "HIL_GPS" not in msgs
    assert "COMMAND_ACK" not in msgs and msgs["BATTERY_STATUS"].battery_remaining == 99


class FakeClock:
    def __init__(self):
        self.now_s, self.slept = 0.0, []

    def __call__(self):
        return self.now_s

    def sleep(self, dt_s):
        self.slept.append(dt_s)
        self.now_s += dt_s


def test_pacer_sleeps_only_when_ahead_and_forgets_long_stalls():
    clock = FakeClock()
    pacer = Pacer(2.0, clock=clock, sleep=clock.sleep)
    pacer.start(0.0)
    pacer.pace(1.0)                                     # 1 s of sim at 2x: due at 0.5 s
    assert clock.slept == [pytest.approx(0.5)]
    clock.now_s += 0.1                                  # behind by 0.1 s: no sleep
    pacer.pace(1.02)
    assert len(clock.slept) == 1
    clock.now_s += 10.0                                 # a stall: baseline moves
    pacer.pace(1.04)
    pacer.pace(1.06)
    assert clock.slept[1:] == [pytest.approx(0.01)]
    assert MAX_LAG_S < 10.0


def test_a_second_sender_cannot_steal_a_live_link(launch):
    sim, peer = launch(*HOVERING_AT_1M)
    peer.heartbeat()
    msgs = peer.fly(5, [HOVER] * 4)
    thief = Peer(sim.port)
    try:
        for _ in range(20):                     # valid frames while the autopilot is live
            thief.heartbeat()
            peer.answer(msgs["HIL_SENSOR"].time_usec, [HOVER] * 4)
            msgs = peer.receive()
        assert msgs["HIL_SENSOR"].time_usec == 25 * TS_US
        thief.answer(msgs["HIL_SENSOR"].time_usec, [0.0] * 4)     # an answer from it is ignored:
        with pytest.raises(socket.timeout):
            peer.receive(timeout_s=0.05)                          # no next step yet
        peer.answer(msgs["HIL_SENSOR"].time_usec, [HOVER] * 4)
        assert peer.receive()["HIL_SENSOR"].time_usec == 26 * TS_US
        thief.sock.settimeout(0.3)
        with pytest.raises(socket.timeout):
            thief.sock.recv(65535)              # it never got a step
    finally:
        thief.close()
    rc, err = sim.stop()
    assert rc == 0 and "moved" not in err and "stopped after" in err


def _this_machines_address() -> str | None:
    """An address of this machine that is not loopback (None if it has none)."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        try:
            s.connect(("192.0.2.123", 9))       # no packet is sent: only routes
            address = s.getsockname()[0]
        except OSError:
            return None
    return None if address.startswith("127.") else address


@pytest.mark.parametrize("allowed", [False, True])
def test_only_loopback_or_an_autopilot_host_may_be_the_autopilot(launch, allowed):
    address = _this_machines_address()
    if address is None:
        pytest.skip("this machine has no address besides loopback")
    args = ["--hil-host", "0.0.0.0"] + (["--autopilot-host", address] if allowed else [])
    sim, local = launch(*HOVERING_AT_1M, *args)
    outsider = Peer(sim.port)
    outsider.sock.close()
    outsider.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    outsider.sock.bind((address, 0))
    outsider.sim = (address, sim.port)
    try:
        outsider.heartbeat()
        if allowed:
            assert outsider.fly(3, [HOVER] * 4)["HIL_SENSOR"].time_usec == 3 * TS_US
        else:
            outsider.sock.settimeout(0.5)
            with pytest.raises(socket.timeout):
                outsider.sock.recv(65535)
            local.heartbeat()                   # loopback is always allowed
            assert local.receive()["HIL_SENSOR"].time_usec == 0
    finally:
        outsider.close()
    rc, err = sim.stop()
    assert rc == 0 and ("ignoring datagrams from udp " + address in err) != allowed, err


def test_realistic_sensors_by_default_and_the_truth_in_every_datagram(launch):
    sim, peer = launch("--sensors", "realistic", *HOVERING_AT_1M)
    peer.heartbeat()
    first = peer.receive()
    assert set(first) == {"HIL_SENSOR", "ODOMETRY", "HIL_STATE_QUATERNION", "BATTERY_STATUS"}
    assert first["HIL_SENSOR"].zacc != pytest.approx(-G_M_S2, abs=1e-5)   # noise and bias
    truth = first["HIL_STATE_QUATERNION"]
    assert truth.time_usec == 0 and truth.alt == 489000 and truth.attitude_quaternion == [1, 0, 0, 0]
    peer.answer(0, [HOVER] * 4)
    gps_at = []
    while len(gps_at) < 2:
        msgs = peer.receive()
        t = msgs["HIL_SENSOR"].time_usec
        if t != peer.last_answer[0]:
            gps_at += [t // TS_US] if "HIL_GPS" in msgs else []
        peer.answer(t, [HOVER] * 4)
    assert gps_at == [11, 31]       # the fixes of t = 0 and 0.2 s, delivered 110 ms later
