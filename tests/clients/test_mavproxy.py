"""MAVProxy 1.8.75 flies the vehicle through its standard input (gcs-expectations.md §6.7).

MAVProxy listens where the vehicle sends (``udpin``); an independent pymavlink listener on
an extra ``--gcs`` port checks that the vehicle actually did what MAVProxy was told."""

from __future__ import annotations

import os
import queue
import re
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from mavkit.geo import PX4_SITL_HOME

from .common import ESTIMATE_SPREAD_V_M, ESTIMATE_V_M, M, command, listen, wait_until
from .conftest import free_udp_port

MAVPROXY = Path(sys.executable).with_name("mavproxy.py")
HOME = PX4_SITL_HOME
DEG_PER_M_LAT = 1 / 111_132.0
MAVPROXY_SPEED = "5"
"""Slower than the pymavlink clients: at 10x the armed vehicle's telemetry (rates in simulation
time, sector mirror included) is more than MAVProxy reads, and its socket drops COMMAND_ACKs."""


class MavProxy:
    """mavproxy.py with stdin/stdout as line-buffered pipes; output read by a thread."""

    def __init__(self, port: int, home_dir: Path):
        env = dict(os.environ, HOME=str(home_dir))
        self.proc = subprocess.Popen(
            [sys.executable, str(MAVPROXY), f"--master=udpin:127.0.0.1:{port}", "--no-state",
             "--streamrate=-1"],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            bufsize=1, env=env, cwd=str(home_dir))
        self.lines: queue.Queue[str] = queue.Queue()
        self.output: list[str] = []
        threading.Thread(target=self._pump, daemon=True).start()

    def _pump(self) -> None:
        for line in self.proc.stdout:
            self.output.append(line.rstrip("\n"))
            self.lines.put(line.rstrip("\n"))

    def send(self, command: str) -> None:
        self.proc.stdin.write(command + "\n")
        self.proc.stdin.flush()

    def expect(self, pattern: str, timeout_s: float = 10.0) -> re.Match:
        regex = re.compile(pattern)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            try:
                line = self.lines.get(timeout=0.1)
            except queue.Empty:
                if self.proc.poll() is not None:
                    break
                continue
            if (match := regex.search(line)):
                return match
        raise AssertionError(f"MAVProxy never printed /{pattern}/ within {timeout_s} s; "
                             f"last output:\n" + "\n".join(self.output[-25:]))

    def command(self, command: str, pattern: str, timeout_s: float = 10.0) -> re.Match:
        self.send(command)
        return self.expect(pattern, timeout_s)

    def param(self, name: str, value: str) -> None:
        """param set, then poll param show until it echoes the value."""
        self.send(f"param set {name} {value}")
        deadline = time.monotonic() + 10
        while time.monotonic() < deadline:
            self.send(f"param show {name}")
            try:
                self.expect(rf"(^|[\s>]){name}\s+{re.escape(value)}(\.0+)?\s*$", 1.0)
                return
            except AssertionError:
                continue
        raise AssertionError(f"{name} never shown as {value}: " + "\n".join(self.output[-25:]))

    def close(self) -> int:
        """``exit``, then EOF. EOF alone races in MAVProxy 1.8.75: its main thread unloads
        the modules and exits while the ``main_loop`` thread may still be in
        ``input_queue.get()``, which then raises "OSError: handle is closed" (seen in about
        1 run of 6, with or without our changes). ``exit`` (with ``requireexit``) makes
        ``main_loop`` itself stop first; the EOF then ends the input loop."""
        if self.proc.poll() is None:
            try:
                self.send("set requireexit True")
                self.send("exit")
                time.sleep(1.0)                     # main_loop polls its input every few ms
                self.proc.stdin.close()
            except BrokenPipeError:
                pass
            try:
                return self.proc.wait(15)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                raise
        return self.proc.returncode


@pytest.fixture
def mavproxy_and_listener(start_sitl, tmp_path):
    extra = free_udp_port()
    sitl, ep = start_sitl(speed=MAVPROXY_SPEED, gcs=[f"127.0.0.1:{extra}"])
    listener = listen(extra)
    quieten(listener)
    mp = MavProxy(ep.gcs_remote[1], tmp_path)
    yield sitl, mp, listener
    if mp.proc.poll() is None:
        mp.proc.kill()
        mp.proc.wait()


QUIET_STREAMS = {30: 500_000, 31: -1, 32: 500_000, 85: -1, 62000: -1}
"""ATTITUDE and LOCAL_POSITION_NED at 2 Hz, ATTITUDE_QUATERNION, POSITION_TARGET_LOCAL_NED and
SECTOR_STABILITY_STATUS (with its NAMED_VALUE_FLOAT mirror) off: a CPU-starved MAVProxy then
keeps up and does not drop the replies it waits for."""


def quieten(conn) -> None:
    for msgid, interval_us in QUIET_STREAMS.items():
        ack = command(conn, M.MAV_CMD_SET_MESSAGE_INTERVAL, msgid, interval_us)
        assert ack.result in (M.MAV_RESULT_ACCEPTED, M.MAV_RESULT_UNSUPPORTED), (msgid, ack)


def drain(conn) -> None:
    while conn.recv_match(blocking=False) is not None:
        pass


def test_mavproxy_flies_the_vehicle_through_its_stdin(mavproxy_and_listener, tmp_path):
    sitl, mp, vehicle = mavproxy_and_listener
    t0 = time.monotonic()
    mp.expect(r"online system 1", 20)
    mp.expect(r"Received \d+ parameters", 10)           # the FTP NAK: the list at once
    assert time.monotonic() - t0 < 10

    # no pre-flight auto-disarm at CLIENT_SPEED x (MAVProxy is slow in simulated time), and a
    # manual disarm at the end
    mp.param("COM_DISARM_PRFLT", "-1")
    mp.param("COM_DISARM_LAND", "-1")

    # mode: the PX4 workaround for `mode NAME` (Hold)
    mp.command("long MAV_CMD_DO_SET_MODE 1 4 3", r"Got COMMAND_ACK: DO_SET_MODE: ACCEPTED")
    wait_until(vehicle, "HEARTBEAT", lambda m: m.custom_mode == 0x03040000, 5, "Hold")

    mp.command("arm throttle", r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED")
    wait_until(vehicle, "HEARTBEAT", lambda m: m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 5, "armed")

    mp.command("takeoff 5", r"Got COMMAND_ACK: NAV_TAKEOFF: ACCEPTED")          # relative
    wait_until(vehicle, "GLOBAL_POSITION_INT", lambda m: abs(m.relative_alt - 5000) < 200, 30,
               "takeoff to 5 m above home")

    # guided: DO_REPOSITION, frame 3 (relative to home), 10 m north and 8 m up
    lat = HOME[0] + 10 * DEG_PER_M_LAT
    mp.command(f"guided {lat:.7f} {HOME[1]:.7f} 8", r"Got COMMAND_ACK: DO_REPOSITION: ACCEPTED")
    drain(vehicle)
    wait_until(vehicle, "LOCAL_POSITION_NED",
               # 8 m above home: home's height is the ground the estimate stood on at arming,
               # within the estimate's vertical error of the origin's (ESTIMATE_V_M)
               lambda m: abs(m.x - 10) < 0.5 and abs(m.y) < 0.5 and abs(m.z + 8) < 0.3 + ESTIMATE_V_M
               and abs(m.vx) < 0.2,
               40, "reposition to 10 m north, 8 m up")
    wait_until(vehicle, "HEARTBEAT", lambda m: m.custom_mode == 0x03040000, 5, "Hold after reposition")

    # wp load: a QGC WPL 110 file whose line 0 is a real first item (MAVProxy sends it as seq 0)
    wpl = tmp_path / "mission.txt"
    rows = [(0, 1, 3, 16, HOME[0] + 5 * DEG_PER_M_LAT, HOME[1], 6),
            (1, 0, 3, 16, HOME[0] + 10 * DEG_PER_M_LAT, HOME[1], 6),
            (2, 0, 3, 16, HOME[0], HOME[1], 6)]
    wpl.write_text("QGC WPL 110\n" + "".join(
        f"{seq}\t{cur}\t{frame}\t{cmd}\t0\t0\t0\t0\t{la:.7f}\t{lo:.7f}\t{alt}\t1\n"
        for seq, cur, frame, cmd, la, lo, alt in rows))
    mp.command(f"wp load {wpl}", r"Got MISSION_ACK: \w+: ACCEPTED", 15)
    wait_until(vehicle, "MISSION_CURRENT", lambda m: m.total == 3, 10, "3 mission items stored")

    mp.param("MPC_XY_CRUISE", "4")

    # land, then disarm
    mp.command("long MAV_CMD_NAV_LAND", r"Got COMMAND_ACK: NAV_LAND: ACCEPTED")
    wait_until(vehicle, "EXTENDED_SYS_STATE", lambda m: m.landed_state == M.MAV_LANDED_STATE_ON_GROUND,
               40, "landed")
    # the estimate's height on the ground over home (the ground estimated at arming): the
    # receiver's change of vertical error since then
    assert abs(wait_until(vehicle, "GLOBAL_POSITION_INT", lambda m: True, 5, "alt").relative_alt) < 300 + 1000 * ESTIMATE_SPREAD_V_M
    mp.command("disarm", r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: ACCEPTED")
    wait_until(vehicle, "HEARTBEAT", lambda m: not m.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED, 5, "disarmed")

    rc = mp.close()
    time.sleep(0.2)                                     # the reader thread takes the last lines
    # EOF is a clean shutdown (every module unloaded, no traceback); MAVProxy 1.8.75 then ends
    # main() with an unconditional sys.exit(1) (mavproxy.py, after the unload loop), so the
    # status is 1, not 0: the clean path is what is checked
    assert rc in (0, 1), "\n".join(mp.output[-30:])
    assert any("Unloading module" in line for line in mp.output), "\n".join(mp.output[-30:])
    assert not any("Traceback" in line for line in mp.output), "\n".join(mp.output)
    assert sitl.poll() is None
    assert not any("Traceback" in line for line in sitl.autopilot.tail)
