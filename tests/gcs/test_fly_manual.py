"""`sectorpilot fly manual` as a user runs it: a scripted stick file, the keyboard UI in a
real terminal (tmux), and bad input; checked with an independent pymavlink listener and the
simulator's true trajectory."""

from __future__ import annotations

import math
import shutil
import struct
import subprocess
import time

import pytest

from gcs_tools.fly_manual import Keyboard
from gcs_tools.launcher import free_udp_port
from tests.clients.common import ESTIMATE_H_M

from .ground import SECTORPILOT, assert_one_line_error, sectorpilot, shared_vehicle

HOLD, POSCTL = 0x03040000, 0x00030000
SPEED = "4"
RC_LOSS_T_S = 3.0       # sticks at a wall rate, COM_RC_LOSS_T in simulation time (test_manual_control)

SCRIPT = """t,x,y,z,r
0,0,0,0.5,0
1,0,0,1,0
4,0,0,0.5,0
12,1,0,0.5,0
15,0,0,0.5,0
28,0,0,0.5,0
"""


REAL32, INT32 = 9, 6                                        # MAV_PARAM_TYPE


def set_param(listener, name: str, value, kind: int) -> None:
    """PARAM_SET from the listener's link (INT32 byte-wise, as PX4), until the echo says so."""
    wire = struct.unpack("<f", struct.pack("<i", value))[0] if kind == INT32 else float(value)
    listener.conn.mav.param_set_send(1, 1, name.encode(), wire, kind)
    deadline = time.monotonic() + 10
    sent = struct.pack("<f", wire)
    while not listener.seen("PARAM_VALUE", lambda m: m.param_id == name
                            and struct.pack("<f", m.param_value) == sent):
        assert time.monotonic() < deadline, f"no echo of {name}"
        time.sleep(0.05)


@pytest.fixture
def slow_vehicle(sitl_pool, gcs_listener):
    """The shared STARMAC at speed 4 with the listener, COM_RC_LOSS_T raised for wall-clock sticks."""
    vehicle = shared_vehicle(sitl_pool, gcs_listener, speed=SPEED)
    set_param(vehicle.listener, "COM_RC_LOSS_T", RC_LOSS_T_S, REAL32)
    return vehicle


def test_fly_manual_script_takes_off_flies_north_and_holds(slow_vehicle, tmp_path):
    script = tmp_path / "sticks.csv"
    script.write_text(SCRIPT)
    L = slow_vehicle.listener
    set_param(L, "COM_RCL_EXCEPT", 2, INT32)              # Hold ignores the end of the sticks
    p = sectorpilot("fly", "manual", "--script", script, "--then", "hold", "--connect", slow_vehicle.connect)
    assert p.returncode == 0, p.stderr
    assert "switching to Position" in p.stderr and "arming" in p.stderr and "switching to Hold" in p.stderr
    assert "note:" not in p.stderr
    assert L.seen("HEARTBEAT", lambda m: m.custom_mode == POSCTL and m.base_mode & 128)
    time.sleep(RC_LOSS_T_S / float(SPEED) + 1.0)            # the sticks are lost by now
    assert L.get("HEARTBEAT").custom_mode == HOLD
    rows = slow_vehicle.truth()
    top = max(-r["down"] for r in rows)
    assert top > 5.0, top                                  # 3 s of full throttle
    assert max(r["north"] for r in rows) > 5.0 and max(r["vn"] for r in rows) > 1.5   # 3 s forward
    assert max(abs(r["east"]) for r in rows) < 0.1 + ESTIMATE_H_M


STABILIZED_SCRIPT = """t,x,y,z,r
0,0,0,0,0
1,0,0,0.6,0
2.5,0,0,0.5,0
3,0,0.3,0.5,0
4,0,0,0.5,0
4.5,0,0,0.5,0
"""


def test_fly_manual_stabilized_script_then_lands(slow_vehicle, tmp_path):
    script = tmp_path / "sticks.csv"
    script.write_text(STABILIZED_SCRIPT)
    p = sectorpilot("fly", "manual", "--script", script, "--mode", "stabilized", "--connect",
                    slow_vehicle.connect)
    assert p.returncode == 0, p.stderr
    assert "switching to Stabilized" in p.stderr and "landing" in p.stderr
    assert slow_vehicle.listener.seen("HEARTBEAT", lambda m: m.custom_mode == 0x00070000)
    rows = slow_vehicle.truth()
    assert max(-r["down"] for r in rows) > 1.0                     # thrust above hover climbs
    assert max(r["roll"] for r in rows) > 0.8 * math.radians(0.3 * 35.0)   # 30 % of MPC_MAN_TILT_MAX
    assert rows[-1]["landed"] == 1.0


def test_fly_manual_stabilized_arming_needs_the_throttle_low(slow_vehicle, tmp_path):
    script = tmp_path / "sticks.csv"
    script.write_text("t,x,y,z,r\n0,0,0,0.5,0\n2,0,0,0.5,0\n")
    p = sectorpilot("fly", "manual", "--script", script, "--mode", "stabilized", "--connect",
                    slow_vehicle.connect)
    assert p.returncode == 1
    assert p.stderr.strip().splitlines()[-1] == ("sectorpilot fly manual: the vehicle refused arming: "
                                                 "Arming denied: high throttle")


def test_fly_manual_keyboard_in_a_terminal(slow_vehicle, tmp_path):
    if shutil.which("tmux") is None:
        pytest.skip("tmux is not installed")
    session = f"sp-manual-{free_udp_port()}"
    status = tmp_path / "status"
    command = (f"{SECTORPILOT} fly manual --keyboard --connect {slow_vehicle.connect} 2> {tmp_path / 'err'}; "
               f"echo $? > {status}")
    subprocess.run(["tmux", "new-session", "-d", "-s", session, "-x", "120", "-y", "20", command], check=True)

    def screen() -> str:
        return subprocess.run(["tmux", "capture-pane", "-p", "-t", session], capture_output=True,
                              text=True).stdout

    def wait_for(text: str, timeout_s: float = 30.0) -> str:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            shown = screen()
            if text in shown:
                return shown
            time.sleep(0.2)
        raise AssertionError(f"{text!r} not on the screen:\n{screen()}")

    def keys(*names: str) -> None:
        subprocess.run(["tmux", "send-keys", "-t", session, *names], check=True)

    try:
        wait_for("mode Position     armed")
        keys(*["Up"] * 10)                                   # throttle 0.5 -> 1.0: climb
        wait_for("throttle (z) 1.00")
        time.sleep(1.0)
        keys("c")                                            # centre everything: hold the height
        wait_for("throttle (z) 0.50")
        keys("w", "w")                                       # pitch forward half
        wait_for("pitch (x) +0.50")
        time.sleep(1.0)
        keys(" ")
        wait_for("pitch (x) +0.00")
        keys("q")
        deadline = time.monotonic() + 30
        while not status.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        assert status.read_text().strip() == "0", (tmp_path / "err").read_text()
    finally:
        subprocess.run(["tmux", "kill-session", "-t", session], capture_output=True)
    assert "landing" in (tmp_path / "err").read_text()      # --then land: landed and disarmed
    assert not slow_vehicle.listener.get("HEARTBEAT").base_mode & 128
    rows = slow_vehicle.truth()
    assert max(-r["down"] for r in rows) > 2.0 and max(r["vn"] for r in rows) > 0.3
    assert rows[-1]["landed"] == 1.0


def test_keyboard_keys_move_latched_sticks():
    k = Keyboard(0.25)
    for key in ("w", "w", "d", "left", "up", "up"):
        k.press(key)
    assert k.value == (0.5, 0.25, 0.6, -0.25)
    for _ in range(20):
        k.press("s")
        k.press("down")
    assert k.value == (-1.0, 0.25, 0.0, -0.25)            # clamped: x to -1, z to 0
    k.press(" ")
    assert k.value == (0.0, 0.0, 0.0, 0.0)                # the throttle stays where it was
    k.press("c")
    assert k.value == (0.0, 0.0, 0.5, 0.0) and not k.quit
    k.press("q")
    assert k.quit


@pytest.mark.parametrize("text, message", [
    ("t,x,y,z\n0,0,0,0.5\n1,0,0,0.5\n", "missing column(s) r"),
    ("t,x,y,z,r\n0,0,0,1.5,0\n1,0,0,0.5,0\n", "line 2: z = 1.5 is outside [0, 1]"),
    ("t,x,y,z,r\n0,-2,0,0.5,0\n1,0,0,0.5,0\n", "line 2: x = -2 is outside [-1, 1]"),
    ("t,x,y,z,r\n0,0,0,0.5,0\n", "needs at least two rows"),
    ("t,x,y,z,r\n0,0,0,half,0\n1,0,0,0.5,0\n", "line 2: z is not a number"),
    ("t,x,y,z,r\n1,0,0,0.5,0\n0,0,0,0.5,0\n", "times must increase"),
])
def test_fly_manual_bad_files_exit_2_with_one_line(tmp_path, text, message):
    script = tmp_path / "bad.csv"
    script.write_text(text)
    assert_one_line_error(sectorpilot("fly", "manual", "--script", script, "--timeout", "1"),
                          contains=message)


def test_fly_manual_bad_options_exit_2_with_one_line(tmp_path):
    assert_one_line_error(sectorpilot("fly", "manual", "--script", tmp_path / "none.csv"),
                          contains="no such file")
    assert_one_line_error(sectorpilot("fly", "manual", "--keyboard"), contains="needs a terminal")
    script = tmp_path / "ok.csv"
    script.write_text(SCRIPT)
    assert_one_line_error(sectorpilot("fly", "manual", "--script", script, "--rate", "0"), contains="--rate")
